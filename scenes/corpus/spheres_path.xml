<!-- Tuning half.  Diffuse spheres of three colours on a floor before a wall, one rectangle
     light, path tracing (max_depth 5): soft shadows and colour bleeding. -->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="4"/>
    <default name="res" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="5"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 1.5, 4.2" target="0, 0.4, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="$sampler">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="white">
        <rgb name="reflectance" value="0.75, 0.75, 0.75"/>
    </bsdf>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="4"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="4"/>
            <translate z="-1.5"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="-0.8" y="0.35" z="0"/>
        <float name="radius" value="0.35"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.15, 0.1"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.05" y="0.45" z="-0.4"/>
        <float name="radius" value="0.45"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.15, 0.6, 0.2"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.8" y="0.25" z="0.4"/>
        <float name="radius" value="0.25"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.15, 0.2, 0.7"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.7" y="0.4" z="1"/>
            <rotate x="1" angle="90"/>
            <rotate z="1" angle="25"/>
            <translate x="0.6" y="2.5" z="0.6"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="10, 10, 10"/>
        </emitter>
    </shape>
</scene>
