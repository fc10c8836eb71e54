<!-- Validation half.  An environment map (assets/sky.pfm: a sky with a small, very bright
     sun) over occluders on a floor: the hierarchical warp of the map draws the light sample. -->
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
        <float name="fov" value="42"/>
        <transform name="to_world">
            <lookat origin="0, 2.8, 4.6" target="0, 0.2, 0" up="0, 1, 0"/>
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
            <scale value="6"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.3" y="0.3" z="0.3"/>
            <rotate y="1" angle="30"/>
            <translate x="-0.6" y="0.3" z="0"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.04" y="0.7" z="0.04"/>
            <rotate y="1" angle="0"/>
            <translate x="0.7" y="0.7" z="-0.5"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="1.0" y="0.04" z="0.04"/>
            <rotate y="1" angle="-20"/>
            <translate x="0.3" y="0.9" z="0.6"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.2" y="0.35" z="-1.2"/>
        <float name="radius" value="0.35"/>
        <ref id="grey"/>
    </shape>
    <emitter type="envmap">
        <string name="filename" value="assets/sky.pfm"/>
    </emitter>
</scene>
