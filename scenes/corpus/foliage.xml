<!-- Tuning half.  Foliage-like cut-outs: 60 small leaves (rectangles at random orientations)
     in a canopy under a rotated rectangle light, casting dappled shadows. -->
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
            <lookat origin="0, 2.8, 4.4" target="0, 0.2, 0" up="0, 1, 0"/>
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
        <ref id="white"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.107" y="0.052" z="1"/>
            <rotate x="1" angle="-64.7"/>
            <rotate y="1" angle="5.2"/>
            <translate x="0.295" y="1.371" z="0.590"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.104" y="0.033" z="1"/>
            <rotate x="1" angle="-91.9"/>
            <rotate y="1" angle="44.4"/>
            <translate x="-0.083" y="1.472" z="0.298"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.063" y="0.038" z="1"/>
            <rotate x="1" angle="-65.0"/>
            <rotate y="1" angle="137.8"/>
            <translate x="0.105" y="1.287" z="-0.974"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.087" y="0.034" z="1"/>
            <rotate x="1" angle="-119.9"/>
            <rotate y="1" angle="156.9"/>
            <translate x="-0.817" y="1.399" z="-0.722"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.102" y="0.039" z="1"/>
            <rotate x="1" angle="-62.3"/>
            <rotate y="1" angle="97.1"/>
            <translate x="-0.697" y="1.108" z="0.965"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.091" y="0.059" z="1"/>
            <rotate x="1" angle="-66.4"/>
            <rotate y="1" angle="53.8"/>
            <translate x="0.427" y="1.102" z="0.882"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.054" y="0.039" z="1"/>
            <rotate x="1" angle="-83.8"/>
            <rotate y="1" angle="0.6"/>
            <translate x="-0.333" y="1.083" z="-0.709"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.099" y="0.044" z="1"/>
            <rotate x="1" angle="-101.1"/>
            <rotate y="1" angle="86.6"/>
            <translate x="0.427" y="1.169" z="-0.380"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.051" y="0.052" z="1"/>
            <rotate x="1" angle="-69.3"/>
            <rotate y="1" angle="3.3"/>
            <translate x="0.491" y="1.029" z="0.950"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.051" y="0.031" z="1"/>
            <rotate x="1" angle="-109.1"/>
            <rotate y="1" angle="171.9"/>
            <translate x="0.691" y="1.183" z="0.157"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.107" y="0.040" z="1"/>
            <rotate x="1" angle="-98.7"/>
            <rotate y="1" angle="94.4"/>
            <translate x="-0.728" y="1.378" z="0.859"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.098" y="0.056" z="1"/>
            <rotate x="1" angle="-117.8"/>
            <rotate y="1" angle="170.2"/>
            <translate x="0.661" y="1.054" z="0.497"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.105" y="0.040" z="1"/>
            <rotate x="1" angle="-64.5"/>
            <rotate y="1" angle="98.1"/>
            <translate x="-0.981" y="1.170" z="0.222"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.055" y="0.034" z="1"/>
            <rotate x="1" angle="-78.6"/>
            <rotate y="1" angle="179.4"/>
            <translate x="-0.450" y="1.158" z="-0.645"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.082" y="0.042" z="1"/>
            <rotate x="1" angle="-105.8"/>
            <rotate y="1" angle="106.9"/>
            <translate x="-0.812" y="1.024" z="0.973"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.053" y="0.057" z="1"/>
            <rotate x="1" angle="-118.0"/>
            <rotate y="1" angle="88.8"/>
            <translate x="0.783" y="1.228" z="-0.156"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.107" y="0.049" z="1"/>
            <rotate x="1" angle="-72.7"/>
            <rotate y="1" angle="19.2"/>
            <translate x="0.812" y="1.065" z="0.463"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.068" y="0.044" z="1"/>
            <rotate x="1" angle="-60.0"/>
            <rotate y="1" angle="153.4"/>
            <translate x="-0.157" y="1.075" z="0.689"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.094" y="0.044" z="1"/>
            <rotate x="1" angle="-102.5"/>
            <rotate y="1" angle="72.7"/>
            <translate x="1.142" y="1.227" z="-0.024"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.108" y="0.049" z="1"/>
            <rotate x="1" angle="-90.0"/>
            <rotate y="1" angle="60.9"/>
            <translate x="-0.848" y="1.189" z="0.977"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.102" y="0.041" z="1"/>
            <rotate x="1" angle="-72.8"/>
            <rotate y="1" angle="139.5"/>
            <translate x="-0.986" y="1.136" z="0.564"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.072" y="0.051" z="1"/>
            <rotate x="1" angle="-103.1"/>
            <rotate y="1" angle="87.4"/>
            <translate x="0.467" y="1.332" z="0.519"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.107" y="0.049" z="1"/>
            <rotate x="1" angle="-85.2"/>
            <rotate y="1" angle="2.1"/>
            <translate x="0.647" y="1.345" z="-0.412"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.078" y="0.055" z="1"/>
            <rotate x="1" angle="-81.2"/>
            <rotate y="1" angle="143.6"/>
            <translate x="0.113" y="1.125" z="0.343"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.100" y="0.041" z="1"/>
            <rotate x="1" angle="-69.4"/>
            <rotate y="1" angle="156.6"/>
            <translate x="-0.365" y="1.322" z="0.476"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.081" y="0.046" z="1"/>
            <rotate x="1" angle="-110.0"/>
            <rotate y="1" angle="150.6"/>
            <translate x="0.452" y="1.488" z="0.913"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.093" y="0.052" z="1"/>
            <rotate x="1" angle="-109.7"/>
            <rotate y="1" angle="140.5"/>
            <translate x="1.050" y="1.239" z="0.383"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.087" y="0.053" z="1"/>
            <rotate x="1" angle="-81.8"/>
            <rotate y="1" angle="129.7"/>
            <translate x="0.194" y="1.333" z="-0.158"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.089" y="0.037" z="1"/>
            <rotate x="1" angle="-78.8"/>
            <rotate y="1" angle="113.6"/>
            <translate x="-1.134" y="1.080" z="-0.118"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.053" y="0.034" z="1"/>
            <rotate x="1" angle="-101.0"/>
            <rotate y="1" angle="32.7"/>
            <translate x="-1.100" y="1.236" z="-0.548"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.073" y="0.048" z="1"/>
            <rotate x="1" angle="-84.6"/>
            <rotate y="1" angle="42.8"/>
            <translate x="-0.736" y="1.018" z="-0.069"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.067" y="0.042" z="1"/>
            <rotate x="1" angle="-113.1"/>
            <rotate y="1" angle="149.6"/>
            <translate x="0.968" y="1.000" z="-0.189"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.056" y="0.046" z="1"/>
            <rotate x="1" angle="-99.6"/>
            <rotate y="1" angle="104.6"/>
            <translate x="-0.303" y="1.018" z="0.227"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.099" y="0.049" z="1"/>
            <rotate x="1" angle="-97.8"/>
            <rotate y="1" angle="25.6"/>
            <translate x="1.100" y="1.409" z="-0.162"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.108" y="0.048" z="1"/>
            <rotate x="1" angle="-98.9"/>
            <rotate y="1" angle="160.8"/>
            <translate x="0.230" y="1.282" z="0.914"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.087" y="0.034" z="1"/>
            <rotate x="1" angle="-82.2"/>
            <rotate y="1" angle="160.4"/>
            <translate x="-1.198" y="1.054" z="0.132"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.067" y="0.059" z="1"/>
            <rotate x="1" angle="-97.2"/>
            <rotate y="1" angle="173.0"/>
            <translate x="-0.298" y="1.216" z="-0.547"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.109" y="0.045" z="1"/>
            <rotate x="1" angle="-95.1"/>
            <rotate y="1" angle="57.4"/>
            <translate x="0.993" y="1.298" z="-0.480"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.079" y="0.034" z="1"/>
            <rotate x="1" angle="-82.7"/>
            <rotate y="1" angle="79.8"/>
            <translate x="1.162" y="1.246" z="-0.427"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.051" y="0.046" z="1"/>
            <rotate x="1" angle="-103.6"/>
            <rotate y="1" angle="168.3"/>
            <translate x="-0.497" y="1.391" z="0.654"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.059" y="0.060" z="1"/>
            <rotate x="1" angle="-102.4"/>
            <rotate y="1" angle="109.4"/>
            <translate x="0.677" y="1.123" z="-0.465"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.095" y="0.034" z="1"/>
            <rotate x="1" angle="-74.4"/>
            <rotate y="1" angle="54.1"/>
            <translate x="-0.061" y="1.322" z="0.208"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.082" y="0.044" z="1"/>
            <rotate x="1" angle="-98.3"/>
            <rotate y="1" angle="134.1"/>
            <translate x="0.080" y="1.168" z="-0.406"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.077" y="0.057" z="1"/>
            <rotate x="1" angle="-66.7"/>
            <rotate y="1" angle="98.2"/>
            <translate x="0.218" y="1.018" z="-0.495"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.085" y="0.051" z="1"/>
            <rotate x="1" angle="-82.1"/>
            <rotate y="1" angle="86.7"/>
            <translate x="-1.165" y="1.389" z="-0.145"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.101" y="0.036" z="1"/>
            <rotate x="1" angle="-102.2"/>
            <rotate y="1" angle="149.4"/>
            <translate x="0.988" y="1.193" z="-0.216"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.076" y="0.039" z="1"/>
            <rotate x="1" angle="-73.2"/>
            <rotate y="1" angle="163.9"/>
            <translate x="-1.041" y="1.418" z="0.389"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.080" y="0.040" z="1"/>
            <rotate x="1" angle="-110.8"/>
            <rotate y="1" angle="105.5"/>
            <translate x="-0.858" y="1.239" z="0.098"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.099" y="0.054" z="1"/>
            <rotate x="1" angle="-80.2"/>
            <rotate y="1" angle="4.6"/>
            <translate x="0.748" y="1.034" z="-0.540"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.092" y="0.031" z="1"/>
            <rotate x="1" angle="-69.5"/>
            <rotate y="1" angle="39.5"/>
            <translate x="0.534" y="1.489" z="0.997"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.058" y="0.039" z="1"/>
            <rotate x="1" angle="-64.9"/>
            <rotate y="1" angle="27.0"/>
            <translate x="0.350" y="1.476" z="0.425"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.087" y="0.031" z="1"/>
            <rotate x="1" angle="-113.5"/>
            <rotate y="1" angle="68.3"/>
            <translate x="0.265" y="1.207" z="-0.678"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.095" y="0.056" z="1"/>
            <rotate x="1" angle="-111.9"/>
            <rotate y="1" angle="77.7"/>
            <translate x="-1.027" y="1.029" z="0.151"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.106" y="0.041" z="1"/>
            <rotate x="1" angle="-116.7"/>
            <rotate y="1" angle="125.5"/>
            <translate x="-0.445" y="1.300" z="-0.021"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.105" y="0.047" z="1"/>
            <rotate x="1" angle="-82.7"/>
            <rotate y="1" angle="47.4"/>
            <translate x="-0.837" y="1.316" z="0.012"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.081" y="0.034" z="1"/>
            <rotate x="1" angle="-105.9"/>
            <rotate y="1" angle="66.8"/>
            <translate x="0.124" y="1.127" z="0.501"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.089" y="0.033" z="1"/>
            <rotate x="1" angle="-79.9"/>
            <rotate y="1" angle="16.4"/>
            <translate x="0.568" y="1.090" z="0.427"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.103" y="0.044" z="1"/>
            <rotate x="1" angle="-100.6"/>
            <rotate y="1" angle="143.4"/>
            <translate x="-0.901" y="1.297" z="-0.523"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.059" y="0.059" z="1"/>
            <rotate x="1" angle="-79.1"/>
            <rotate y="1" angle="40.2"/>
            <translate x="-1.129" y="1.363" z="-0.893"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.099" y="0.034" z="1"/>
            <rotate x="1" angle="-82.5"/>
            <rotate y="1" angle="63.8"/>
            <translate x="-0.921" y="1.486" z="0.330"/>
        </transform>
        <ref id="leaf"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.6" y="0.4" z="1"/>
            <rotate x="1" angle="90"/>
            <rotate z="1" angle="20"/>
            <rotate y="1" angle="35"/>
            <translate x="0.4" y="3.0" z="-0.2"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="12, 12, 12"/>
        </emitter>
    </shape>
</scene>
