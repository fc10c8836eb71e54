<!-- Soft shadows of a large rectangular light over occluders of different shapes and
     orientations: thin bars, a rotated box, spheres.  One file serves every sampler:
       mi.load_file('scenes/bars.xml', sampler='ldsampler', spp=4, light_samples=16, res=256)
     ART: sampler='art' (progressive), 'art_tiled' or 'art_multiclass' (light group = the
     direct integrator's emitter samples; use mitsuba_art.load_file to resolve it). -->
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
            <lookat origin="0, 2.4, 5.0" target="0, 0.1, 0" up="0, 1, 0"/>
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

    <!-- thin bars at two heights, one across the other -->
    <shape type="cube">
        <transform name="to_world">
            <scale x="1.6" y="0.04" z="0.04"/>
            <translate x="-0.6" y="0.9" z="-1.0"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.04" y="0.04" z="1.3"/>
            <translate x="-1.4" y="0.5" z="0.2"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <!-- a box rotated about two axes -->
    <shape type="cube">
        <transform name="to_world">
            <scale value="0.35"/>
            <rotate y="1" angle="33"/>
            <rotate x="1" angle="20"/>
            <translate x="0.9" y="0.6" z="0.6"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <!-- spheres at different heights -->
    <shape type="sphere">
        <point name="center" x="-0.3" y="0.45" z="0.9"/>
        <float name="radius" value="0.3"/>
        <ref id="grey"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.4" y="1.2" z="-0.3"/>
        <float name="radius" value="0.18"/>
        <ref id="grey"/>
    </shape>

    <!-- the large area light -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.9" y="0.6" z="1"/>
            <rotate x="1" angle="90"/>
            <translate y="2.6"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="9, 9, 9"/>
        </emitter>
    </shape>
</scene>
