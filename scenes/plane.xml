<!-- Free space: a large flat floor. Terrain only; spheres are attached by letitroll in code. -->
<mujoco model="plane">
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.84 0.86" rgb2="0.72 0.75 0.78"
             width="512" height="512"/>
    <material name="floor" texture="grid" texrepeat="50 50" reflectance="0.05"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 30" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.1" material="floor"/>
  </worldbody>
</mujoco>
