<!-- Validation half.  Nine small spherical lights of unequal power (a factor 40 between the
     weakest and the strongest) above occluders: emitter selection splits the light sample. -->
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
            <lookat origin="0, 3.0, 4.6" target="0, 0.2, 0" up="0, 1, 0"/>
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
            <scale x="0.3" y="0.3" z="0.3"/>
            <rotate y="1" angle="20"/>
            <translate x="-0.5" y="0.3" z="0.2"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.05" y="0.6" z="0.05"/>
            <rotate y="1" angle="0"/>
            <translate x="0.6" y="0.6" z="-0.4"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.8" y="0.04" z="0.04"/>
            <rotate y="1" angle="60"/>
            <translate x="0.2" y="0.7" z="0.8"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.3" y="0.35" z="-1.0"/>
        <float name="radius" value="0.3"/>
        <ref id="grey"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="-1.2" y="2.2" z="-1.0"/>
        <float name="radius" value="0.06"/>
        <emitter type="area">
            <rgb name="radiance" value="40, 40, 40"/>
        </emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="2.4" z="-1.2"/>
        <float name="radius" value="0.06"/>
        <emitter type="area">
            <rgb name="radiance" value="3, 3, 3"/>
        </emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.2" y="2.1" z="-0.8"/>
        <float name="radius" value="0.06"/>
        <emitter type="area">
            <rgb name="radiance" value="12, 12, 12"/>
        </emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="-1.0" y="2.6" z="0.3"/>
        <float name="radius" value="0.06"/>
        <emitter type="area">
            <rgb name="radiance" value="1, 1, 1"/>
        </emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.1" y="2.0" z="0.1"/>
        <float name="radius" value="0.06"/>
        <emitter type="area">
            <rgb name="radiance" value="25, 25, 25"/>
        </emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.1" y="2.5" z="0.4"/>
        <float name="radius" value="0.06"/>
        <emitter type="area">
            <rgb name="radiance" value="6, 6, 6"/>
        </emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="-0.9" y="2.3" z="1.3"/>
        <float name="radius" value="0.06"/>
        <emitter type="area">
            <rgb name="radiance" value="2, 2, 2"/>
        </emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.2" y="2.7" z="1.4"/>
        <float name="radius" value="0.06"/>
        <emitter type="area">
            <rgb name="radiance" value="18, 18, 18"/>
        </emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.3" y="2.2" z="1.2"/>
        <float name="radius" value="0.06"/>
        <emitter type="area">
            <rgb name="radiance" value="9, 9, 9"/>
        </emitter>
    </shape>
</scene>
