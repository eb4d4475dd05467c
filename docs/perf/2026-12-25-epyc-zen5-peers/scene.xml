<scene version="3.0.0">
  <integrator type="direct"><integer name="emitter_samples" value="1"/><integer name="bsdf_samples" value="0"/></integrator>
  <sensor type="perspective">
    <float name="fov" value="40"/><string name="fov_axis" value="y"/>
    <transform name="to_world"><lookat origin="0, 2, 7" target="0, 0.8, 0" up="0, 1, 0"/></transform>
    <sampler type="independent"><integer name="sample_count" value="1"/></sampler>
    <film type="hdrfilm"><integer name="width" value="1280"/><integer name="height" value="960"/><rfilter type="box"/><string name="pixel_format" value="rgb"/><string name="file_format" value="pfm"/></film>
  </sensor>
  <emitter type="point"><point name="position" value="-4, 6, 5"/><rgb name="intensity" value="3.14159265, 3.14159265, 3.14159265"/></emitter>
  <shape type="obj"><string name="filename" value="/tmp/tmp.irowzjeUb7/bumpy1m.obj"/><transform name="to_world"><scale value="1, 1, 1"/><translate value="-1.2, 1, 0"/></transform><bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf></shape>
  <shape type="sphere"><point name="center" value="1.3, 1, 0"/><float name="radius" value="1"/><bsdf type="diffuse"><rgb name="reflectance" value="0.05, 0.05, 0.05"/></bsdf></shape>
  <shape type="rectangle"><transform name="to_world"><scale value="1000.0"/><rotate x="1" angle="-90"/><translate value="0, 0, 0"/></transform><bsdf type="diffuse"><texture type="checkerboard" name="reflectance"><rgb name="color0" value="0.1, 0.1, 0.1"/><rgb name="color1" value="0.9, 0.9, 0.9"/><transform name="to_uv"><scale value="1000"/></transform></texture></bsdf></shape>
</scene>
