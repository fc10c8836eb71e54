<!-- Validation half.  A thin-lens camera focused on the middle row of posts (the others
     defocused) under a rectangle light: the aperture draws a 2D sample before the light. -->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="4"/>
    <default name="light_samples" value="1"/>
    <default name="res" value="64"/>

    <integrator type="direct">
        <integer name="emitter_samples" value="$light_samples"/>
        <integer name="bsdf_samples" value="0"/>
    </integrator>

    <sensor type="thinlens">
        <float name="fov" value="38"/>
        <float name="aperture_radius" value="0.12"/>
        <float name="focus_distance" value="4.6"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, 4.4" target="0, 0.4, 0" up="0, 1, 0"/>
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
            <scale x="0.04" y="0.5" z="0.04"/>
            <rotate y="1" angle="0"/>
            <translate x="-1.05" y="0.5" z="-1.5"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.04" y="0.5" z="0.04"/>
            <rotate y="1" angle="0"/>
            <translate x="-0.15000000000000002" y="0.5" z="-1.5"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.04" y="0.5" z="0.04"/>
            <rotate y="1" angle="0"/>
            <translate x="0.75" y="0.5" z="-1.5"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.04" y="0.5" z="0.04"/>
            <rotate y="1" angle="0"/>
            <translate x="-0.9" y="0.5" z="0"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.04" y="0.5" z="0.04"/>
            <rotate y="1" angle="0"/>
            <translate x="0.0" y="0.5" z="0"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.04" y="0.5" z="0.04"/>
            <rotate y="1" angle="0"/>
            <translate x="0.9" y="0.5" z="0"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.04" y="0.5" z="0.04"/>
            <rotate y="1" angle="0"/>
            <translate x="-0.75" y="0.5" z="1.5"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.04" y="0.5" z="0.04"/>
            <rotate y="1" angle="0"/>
            <translate x="0.15000000000000002" y="0.5" z="1.5"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.04" y="0.5" z="0.04"/>
            <rotate y="1" angle="0"/>
            <translate x="1.05" y="0.5" z="1.5"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.6" y="0.4" z="1"/>
            <rotate x="1" angle="90"/>
            <rotate z="1" angle="10"/>
            <rotate y="1" angle="-20"/>
            <translate x="0.4" y="2.6" z="-0.3"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="14, 14, 14"/>
        </emitter>
    </shape>
</scene>
