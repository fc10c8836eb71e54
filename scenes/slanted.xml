<!-- Shadows whose edges are aligned neither with the light nor with the image axes:
     slabs and a disk at arbitrary angles under a rotated rectangular light.
     Parameters as in bars.xml. -->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="4"/>
    <default name="light_samples" value="16"/>
    <default name="res" value="256"/>

    <integrator type="direct">
        <integer name="emitter_samples" value="$light_samples"/>
        <integer name="bsdf_samples" value="0"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="38"/>
        <transform name="to_world">
            <lookat origin="0.8, 2.2, 4.8" target="0, 0.1, 0" up="0, 1, 0"/>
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
    <bsdf type="twosided" id="slab">
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.35, 0.35, 0.4"/>
        </bsdf>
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
            <scale x="0.9" y="0.03" z="0.25"/>
            <rotate y="1" angle="27"/>
            <rotate z="1" angle="11"/>
            <translate x="-0.6" y="0.8" z="-0.4"/>
        </transform>
        <ref id="slab"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.6" y="0.03" z="0.6"/>
            <rotate y="1" angle="-41"/>
            <rotate x="1" angle="17"/>
            <translate x="0.8" y="0.7" z="0.5"/>
        </transform>
        <ref id="slab"/>
    </shape>
    <shape type="disk">
        <transform name="to_world">
            <scale value="0.35"/>
            <rotate x="1" angle="-70"/>
            <rotate y="1" angle="23"/>
            <translate x="-0.4" y="0.6" z="0.9"/>
        </transform>
        <ref id="slab"/>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.8" y="0.35" z="1"/>
            <rotate z="1" angle="37"/>
            <rotate x="1" angle="90"/>
            <translate x="0.2" y="2.4" z="0.1"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="12, 12, 12"/>
        </emitter>
    </shape>
</scene>
