<?xml version="1.0" encoding="utf-8"?>
<!-- A rough gold torus knot (knot.ply: binary PLY with normals and uvs, made by
     scripts/mitsuba_scenes/make_assets.py) on a disk, in front of a wall, under a
     rectangular area light, written for photonlab. `-D knot=white` makes the knot
     diffuse. -->
<scene version="3.0.0">
    <default name="spp" value="16"/>
    <default name="knot" value="gold"/>

    <integrator type="path">
        <integer name="max_depth" value="-1"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="32"/>
        <string name="fov_axis" value="y"/>
        <transform name="to_world">
            <lookat origin="0, 1.3, 4.2" target="0, 0.1, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="160"/>
            <integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <bsdf type="roughconductor" id="gold">
        <string name="material" value="Au"/>
        <string name="distribution" value="ggx"/>
        <float name="alpha" value="0.2"/>
    </bsdf>
    <bsdf type="diffuse" id="white">
        <rgb name="reflectance" value="0.7, 0.7, 0.7"/>
    </bsdf>

    <shape type="ply">
        <string name="filename" value="knot.ply"/>
        <transform name="to_world">
            <translate y="0.45"/>
        </transform>
        <ref id="$knot"/>
    </shape>

    <shape type="disk">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale value="2.2"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.55, 0.5, 0.45"/>
        </bsdf>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale x="2.5" y="1.6"/>
            <translate y="1.2" z="-1.6"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.3, 0.35, 0.45"/>
        </bsdf>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="90"/>
            <translate y="2.6" z="0.4"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="12, 11, 9.5"/>
        </emitter>
    </shape>
</scene>
