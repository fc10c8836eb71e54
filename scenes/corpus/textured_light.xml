<!-- Validation half.  A large area light whose radiance is a checkerboard (0.125 and 1: a scale-free ratio of 8), over a slanted
     plate and a post: the light sample meets a discontinuous integrand on the light itself. -->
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
            <lookat origin="0, 2.4, 4.4" target="0, 0.3, 0" up="0, 1, 0"/>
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
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.9" y="0.6" z="1"/>
            <rotate x="1" angle="-62"/>
            <rotate y="1" angle="25"/>
            <translate x="0" y="0.7" z="0"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="1.0" y="0.7" z="1"/>
            <rotate x="1" angle="90"/>
            <rotate z="1" angle="15"/>
            <translate y="2.6"/>
        </transform>
        <emitter type="area">
            <texture type="checkerboard" name="radiance">
                <rgb name="color0" value="0.125, 0.125, 0.125"/>
                <rgb name="color1" value="1, 1, 1"/>
                <transform name="to_uv">
                    <scale x="4" y="3"/>
                </transform>
            </texture>
        </emitter>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.05" y="0.5" z="0.05"/>
            <rotate y="1" angle="0"/>
            <translate x="-0.9" y="0.5" z="0.6"/>
        </transform>
        <ref id="grey"/>
    </shape>
</scene>
