<!-- A small, high light and tall thin posts: long penumbrae that widen with the distance
     from each post's foot.  Parameters as in bars.xml. -->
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
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 2.9, 5.2" target="0, 0.2, -0.4" up="0, 1, 0"/>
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

    <shape type="cylinder">
        <float name="radius" value="0.05"/>
        <point name="p0" x="-0.8" y="0" z="0.4"/>
        <point name="p1" x="-0.8" y="1.6" z="0.4"/>
        <ref id="white"/>
    </shape>
    <shape type="cylinder">
        <float name="radius" value="0.08"/>
        <point name="p0" x="0.2" y="0" z="0.9"/>
        <point name="p1" x="0.2" y="1.2" z="0.9"/>
        <ref id="white"/>
    </shape>
    <shape type="cylinder">
        <float name="radius" value="0.04"/>
        <point name="p0" x="0.9" y="0" z="-0.2"/>
        <point name="p1" x="0.9" y="2.0" z="-0.2"/>
        <ref id="white"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="-0.8" y="1.7" z="0.4"/>
        <float name="radius" value="0.14"/>
        <ref id="white"/>
    </shape>

    <!-- small light, high and behind the posts: shadows fall toward the camera -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.18"/>
            <rotate x="1" angle="90"/>
            <translate x="-0.6" y="2.6" z="-1.8"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="220, 220, 220"/>
        </emitter>
    </shape>
</scene>
