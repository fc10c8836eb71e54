<!-- Several lights: a rectangle, a sphere and a disk emitter of different sizes and
     brightness over a floor with occluders.  Stresses emitter selection: the direct
     integrator picks an emitter with the light sample and reuses its rescaled part for
     the position on that emitter, so strata of the light group are split between
     three lights with overlapping penumbrae.  The emitters are out of view.
     One file serves every sampler:
       mi.load_file('scenes/several_lights.xml', sampler='ldsampler', spp=4, light_samples=16, res=256)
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
            <lookat origin="0, 3.2, 4.2" target="0, 0.2, 0" up="0, 1, 0"/>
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
        <transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
        <ref id="white"/>
    </shape>

    <!-- occluders: a pole, a slab rotated about y, a sphere -->
    <shape type="cylinder">
        <point name="p0" x="-0.5" y="0" z="0.2"/>
        <point name="p1" x="-0.5" y="1.1" z="0.2"/>
        <float name="radius" value="0.06"/>
        <ref id="grey"/>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale x="0.5" y="0.03" z="0.25"/><rotate y="1" angle="25"/><translate x="0.5" y="0.7" z="-0.2"/></transform>
        <ref id="grey"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.1" y="0.35" z="0.9"/>
        <float name="radius" value="0.25"/>
        <ref id="grey"/>
    </shape>

    <!-- three emitters: a large rectangle, a small bright sphere, a disk -->
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.6" y="0.4"/><rotate x="1" angle="90"/><translate x="-0.8" y="2.4" z="-0.3"/></transform>
        <emitter type="area"><rgb name="radiance" value="6, 6, 5.5"/></emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.2" y="3.0" z="2.2"/>
        <float name="radius" value="0.12"/>
        <emitter type="area"><rgb name="radiance" value="40, 36, 30"/></emitter>
    </shape>
    <shape type="disk">
        <transform name="to_world"><scale value="0.3"/><rotate x="1" angle="90"/><translate x="0.4" y="2.2" z="-1.1"/></transform>
        <emitter type="area"><rgb name="radiance" value="7, 8, 10"/></emitter>
    </shape>
</scene>
