<?xml version="1.0" encoding="utf-8"?>
<!-- Textures under an environment map, written for photonlab: a checkerboard floor, a
     sphere with a PNG texture, a cube with a JPEG texture (nearest filtering, mirrored
     wrap), lit only by a procedural lat-long sky (sky.exr, made by
     scripts/mitsuba_scenes/make_assets.py) turned 30 degrees about +y. -->
<scene version="3.0.0">
    <default name="spp" value="16"/>

    <integrator type="path"/>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <string name="fov_axis" value="smaller"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, 4.5" target="0, 0.4, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="192"/>
            <integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <emitter type="envmap">
        <string name="filename" value="sky.exr"/>
        <float name="scale" value="1.0"/>
        <transform name="to_world">
            <rotate y="1" angle="30"/>
        </transform>
    </emitter>

    <texture type="bitmap" id="tiles">
        <string name="filename" value="tiles.png"/>
    </texture>

    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale value="6"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.7, 0.7, 0.65"/>
                <rgb name="color1" value="0.15, 0.15, 0.18"/>
                <transform name="to_uv">
                    <scale x="12" y="12"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="-0.8" y="0.6" z="0"/>
        <float name="radius" value="0.6"/>
        <bsdf type="diffuse">
            <ref name="reflectance" id="tiles"/>
        </bsdf>
    </shape>

    <shape type="cube">
        <transform name="to_world">
            <scale value="0.45"/>
            <rotate y="1" angle="35"/>
            <translate x="0.9" y="0.45" z="0.2"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <texture type="bitmap" name="reflectance">
                    <string name="filename" value="stripes.jpg"/>
                    <string name="filter_type" value="nearest"/>
                    <string name="wrap_mode" value="mirror"/>
                    <transform name="to_uv">
                        <scale x="2" y="1"/>
                    </transform>
                </texture>
            </bsdf>
        </bsdf>
    </shape>
</scene>
