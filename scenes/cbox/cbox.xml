<?xml version="1.0" encoding="utf-8"?>
<!-- The Cornell box with a glass sphere and a mirror sphere and a small light on the
     ceiling, written for photonlab (walls and light in meshes/, made by
     scripts/mitsuba_scenes/make_assets.py). The box is [-1, 1]^3, open towards +z.

     The parameters `left_sphere` and `right_sphere` name the BSDF of each sphere
     (mirror, glass, white): `photonlab render cbox.xml -D right_sphere=white`. -->
<scene version="3.0.0">
    <default name="spp" value="16"/>
    <default name="res" value="256"/>
    <default name="left_sphere" value="mirror"/>
    <default name="right_sphere" value="glass"/>

    <integrator type="path">
        <integer name="max_depth" value="-1"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="39.3"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="0, 0, 3.9" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="white">
        <rgb name="reflectance" value="0.725, 0.71, 0.68"/>
    </bsdf>
    <bsdf type="diffuse" id="red">
        <rgb name="reflectance" value="0.63, 0.065, 0.05"/>
    </bsdf>
    <bsdf type="diffuse" id="green">
        <rgb name="reflectance" value="0.14, 0.45, 0.091"/>
    </bsdf>
    <bsdf type="dielectric" id="glass">
        <float name="int_ior" value="1.5"/>
        <float name="ext_ior" value="1.0"/>
    </bsdf>
    <bsdf type="conductor" id="mirror">
        <string name="material" value="none"/>
    </bsdf>
    <bsdf type="diffuse" id="black">
        <rgb name="reflectance" value="0"/>
    </bsdf>

    <shape type="obj">
        <string name="filename" value="meshes/floor.obj"/>
        <ref id="white"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/ceiling.obj"/>
        <ref id="white"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/back.obj"/>
        <ref id="white"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/left.obj"/>
        <ref id="red"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/right.obj"/>
        <ref id="green"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/light.obj"/>
        <ref id="black"/>
        <emitter type="area">
            <rgb name="radiance" value="18.4, 15.6, 8.0"/>
        </emitter>
    </shape>

    <shape type="sphere">
        <point name="center" x="-0.45" y="-0.6" z="-0.35"/>
        <float name="radius" value="0.4"/>
        <ref id="$left_sphere"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.45" y="-0.6" z="0.3"/>
        <float name="radius" value="0.4"/>
        <ref id="$right_sphere"/>
    </shape>
</scene>
