<!-- Tuning half.  Direct illumination with multiple importance sampling (one emitter and one
     BSDF sample): a rough plastic floor and a rough metal sphere under a rectangle light. -->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="4"/>
    <default name="light_samples" value="1"/>
    <default name="res" value="64"/>

    <integrator type="direct">
        <integer name="emitter_samples" value="$light_samples"/>
        <integer name="bsdf_samples" value="1"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 1.8, 4.2" target="0, 0.3, 0" up="0, 1, 0"/>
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
    <bsdf type="diffuse" id="leaf">
        <rgb name="reflectance" value="0.2, 0.45, 0.15"/>
    </bsdf>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="4"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="roughplastic">
            <rgb name="diffuse_reflectance" value="0.3, 0.3, 0.35"/>
            <float name="alpha" value="0.1"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.2" y="0.45" z="0"/>
        <float name="radius" value="0.45"/>
        <bsdf type="roughconductor">
            <string name="material" value="Cu"/>
            <float name="alpha" value="0.2"/>
        </bsdf>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.04" y="0.5" z="0.04"/>
            <translate x="-0.8" y="0.5" z="0.5"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.5" y="0.3" z="1"/>
            <rotate x="1" angle="90"/>
            <rotate z="1" angle="-15"/>
            <rotate y="1" angle="10"/>
            <translate x="-0.2" y="2.4" z="-0.4"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="14, 14, 14"/>
        </emitter>
    </shape>
</scene>
