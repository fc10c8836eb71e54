<!-- Validation half.  Top view of thin rods lying at several heights and angles over a floor,
     under a rectangle light rotated about two axes: long thin penumbrae at every orientation. -->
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
            <lookat origin="0, 5.5, 0.01" target="0, 0, 0" up="0, 1, 0"/>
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
            <scale x="1.5" y="0.015" z="0.015"/>
            <rotate y="1" angle="0"/>
            <translate x="-0.2" y="0.25" z="-0.9"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="1.5" y="0.015" z="0.015"/>
            <rotate y="1" angle="26"/>
            <translate x="-0.13" y="0.43" z="-0.6"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="1.5" y="0.015" z="0.015"/>
            <rotate y="1" angle="52"/>
            <translate x="-0.06" y="0.61" z="-0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="1.5" y="0.015" z="0.015"/>
            <rotate y="1" angle="78"/>
            <translate x="0.01" y="0.79" z="-0.0"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="1.5" y="0.015" z="0.015"/>
            <rotate y="1" angle="104"/>
            <translate x="0.08" y="0.97" z="0.3"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="1.5" y="0.015" z="0.015"/>
            <rotate y="1" angle="130"/>
            <translate x="0.15" y="1.15" z="0.6"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="1.5" y="0.015" z="0.015"/>
            <rotate y="1" angle="156"/>
            <translate x="0.22" y="1.33" z="0.9"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.7" y="0.25" z="1"/>
            <rotate x="1" angle="90"/>
            <rotate z="1" angle="-40"/>
            <rotate y="1" angle="40"/>
            <translate x="2.6" y="2.8" z="0.4"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="20, 20, 20"/>
        </emitter>
    </shape>
</scene>
