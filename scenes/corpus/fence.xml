<!-- Validation half.  A picket fence (thin slats and two rails) under a rotated rectangle
     light low on one side: a comb of parallel penumbrae on the ground. -->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="4"/>
    <default name="light_samples" value="1"/>
    <default name="res" value="64"/>

    <integrator type="direct">
        <integer name="emitter_samples" value="$light_samples"/>
        <integer name="bsdf_samples" value="0"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 2.6, 4.2" target="0, 0.2, 0" up="0, 1, 0"/>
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
    <bsdf type="diffuse" id="grey">
        <rgb name="reflectance" value="0.4, 0.4, 0.42"/>
    </bsdf>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="4"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.025" y="0.5" z="0.025"/>
            <rotate y="1" angle="0"/>
            <translate x="-1.35" y="0.5" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.025" y="0.5" z="0.025"/>
            <rotate y="1" angle="0"/>
            <translate x="-1.105" y="0.5" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.025" y="0.5" z="0.025"/>
            <rotate y="1" angle="0"/>
            <translate x="-0.86" y="0.5" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.025" y="0.5" z="0.025"/>
            <rotate y="1" angle="0"/>
            <translate x="-0.615" y="0.5" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.025" y="0.5" z="0.025"/>
            <rotate y="1" angle="0"/>
            <translate x="-0.37" y="0.5" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.025" y="0.5" z="0.025"/>
            <rotate y="1" angle="0"/>
            <translate x="-0.125" y="0.5" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.025" y="0.5" z="0.025"/>
            <rotate y="1" angle="0"/>
            <translate x="0.12" y="0.5" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.025" y="0.5" z="0.025"/>
            <rotate y="1" angle="0"/>
            <translate x="0.365" y="0.5" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.025" y="0.5" z="0.025"/>
            <rotate y="1" angle="0"/>
            <translate x="0.61" y="0.5" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.025" y="0.5" z="0.025"/>
            <rotate y="1" angle="0"/>
            <translate x="0.855" y="0.5" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.025" y="0.5" z="0.025"/>
            <rotate y="1" angle="0"/>
            <translate x="1.1" y="0.5" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.025" y="0.5" z="0.025"/>
            <rotate y="1" angle="0"/>
            <translate x="1.345" y="0.5" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="1.5" y="0.025" z="0.02"/>
            <rotate y="1" angle="0"/>
            <translate x="0" y="0.3" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="1.5" y="0.025" z="0.02"/>
            <rotate y="1" angle="0"/>
            <translate x="0" y="0.8" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.5" y="0.3" z="1"/>
            <rotate x="1" angle="90"/>
            <rotate z="1" angle="-35"/>
            <rotate y="1" angle="20"/>
            <translate x="-0.6" y="2.4" z="-2.2"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="16, 16, 16"/>
        </emitter>
    </shape>
</scene>
