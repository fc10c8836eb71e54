<!-- A box room: axis-aligned walls and boxes under a ceiling rectangle light.
     Stresses pixel antialiasing of axis-aligned edges (box silhouettes, wall corners),
     which dominates the error at 4 spp and rewards samplers whose 1D projections are
     stratified (N-rooks), next to the soft shadows the boxes cast on the floor and walls.
     One file serves every sampler:
       mi.load_file('scenes/box_room.xml', sampler='ldsampler', spp=4, light_samples=16, res=256)
     ART: sampler='art' (progressive), 'art_tiled' or 'art_multiclass' (use mitsuba_art.load_file). -->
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
            <lookat origin="0, 1.2, 3.9" target="0, 0.7, 0" up="0, 1, 0"/>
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

    <bsdf type="diffuse" id="wall">
        <rgb name="reflectance" value="0.7, 0.7, 0.68"/>
    </bsdf>
    <bsdf type="diffuse" id="red">
        <rgb name="reflectance" value="0.6, 0.12, 0.1"/>
    </bsdf>
    <bsdf type="diffuse" id="blue">
        <rgb name="reflectance" value="0.12, 0.2, 0.6"/>
    </bsdf>
    <bsdf type="diffuse" id="box">
        <rgb name="reflectance" value="0.55, 0.55, 0.5"/>
    </bsdf>

    <!-- floor, back wall, side walls (the room is 3 x 2.4 x 3, open towards the camera) -->
    <shape type="rectangle">
        <transform name="to_world"><scale x="1.5" y="1.5"/><rotate x="1" angle="-90"/></transform>
        <ref id="wall"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="1.5" y="1.2"/><translate y="1.2" z="-1.5"/></transform>
        <ref id="wall"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="1.5" y="1.2"/><rotate y="1" angle="90"/><translate x="-1.5" y="1.2"/></transform>
        <ref id="red"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="1.5" y="1.2"/><rotate y="1" angle="-90"/><translate x="1.5" y="1.2"/></transform>
        <ref id="blue"/>
    </shape>

    <!-- axis-aligned boxes: a tall one, a flat one, a small one on top of it -->
    <shape type="cube">
        <transform name="to_world"><scale x="0.3" y="0.7" z="0.3"/><translate x="-0.6" y="0.7" z="-0.5"/></transform>
        <ref id="box"/>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale x="0.45" y="0.2" z="0.35"/><translate x="0.55" y="0.2" z="0.1"/></transform>
        <ref id="box"/>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale value="0.12"/><translate x="0.45" y="0.52" z="0.1"/></transform>
        <ref id="box"/>
    </shape>

    <!-- the ceiling light (out of view: the comparison is about its soft shadows) -->
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.5" y="0.35"/><rotate x="1" angle="90"/><translate y="2.39" z="-0.2"/></transform>
        <emitter type="area">
            <rgb name="radiance" value="12, 12, 12"/>
        </emitter>
    </shape>
</scene>
