<!-- Validation half.  An interior lit mostly indirectly: a closed room whose only light
     faces the ceiling from behind a partition, so that almost every pixel sees bounce light
     (path tracing, max_depth 5). -->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="4"/>
    <default name="res" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="5"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="60"/>
        <transform name="to_world">
            <lookat origin="0.8, 1.0, 0.9" target="-0.3, 0.8, -0.6" up="0, 1, 0"/>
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
        <rgb name="reflectance" value="0.73, 0.73, 0.73"/>
    </bsdf>
    <bsdf type="diffuse" id="red">
        <rgb name="reflectance" value="0.63, 0.065, 0.05"/>
    </bsdf>
    <bsdf type="diffuse" id="green">
        <rgb name="reflectance" value="0.14, 0.45, 0.091"/>
    </bsdf>
    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="90"/>
            <translate y="2"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <translate y="1" z="-1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <rotate y="1" angle="90"/>
            <translate x="-1" y="1"/>
        </transform>
        <ref id="red"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <rotate y="1" angle="-90"/>
            <translate x="1" y="1"/>
        </transform>
        <ref id="green"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="1" y="1" z="1"/>
            <translate y="1" z="1"/>
            <rotate y="1" angle="180"/>
            <translate z="2"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.5" y="0.6" z="0.02"/>
            <translate x="-0.5" y="0.6" z="-0.4"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.3" y="0.15" z="1"/>
            <rotate x="1" angle="-90"/>
            <translate x="-0.5" y="0.3" z="-0.7"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="30, 28, 24"/>
        </emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.4" y="0.3" z="0.0"/>
        <float name="radius" value="0.3"/>
        <ref id="white"/>
    </shape>
</scene>
