<!--
The cart-pole of Barto, Sutton & Anderson (1983), "Neuronlike adaptive elements
that can solve difficult learning control problems".

  cart       M  = 1.0 kg on an unbounded horizontal slider (joint `slider`, qpos[0] = x)
  pole       m  = 0.1 kg, a uniform rod of full length 2l = 1.0 m hinged on the cart
             (joint `hinge`, qpos[1] = theta, 0 upright, positive toward +x);
             inertia about its centre m (2l)^2 / 12
  gravity    g  = 9.8 m/s^2
  friction   mu_c = 0.0005 N dry friction of the cart (slider frictionloss),
             mu_p = 0.000002 N m s viscous friction of the pole (hinge damping)
  force      F along +x on the cart, actuator `force`, ctrl in newtons

Contacts are off: the floor, the rails, the posts at Barto's track ends (+-2.4 m,
a failure condition of the tasks, not a stop) and the goal pad at x = 1 m are
only for watching. The floor is an infinite plane drawn around the camera
(tasks.cartpole.Physics.render re-centres it in dm_control's renders); the
rails, featureless, ride with the cart, so they look endless wherever it goes.
MuJoCo renders in single precision: geoms sit within 1 cm of their places out to
|x| = 1e5 m and 3 cm out to 5e5 m, past the 3.8e5 m that a balanced cart
(|theta| < 12 deg: mean acceleration below g tan 12 deg = 2.1 m/s^2) can reach
in 600 s; a cart pushed much farther renders coarsely (25 cm at 3e6 m).

RK4, one 0.02 s step per control period: the chapter's sample period, and twice
the speed of two 0.01 s substeps, whose errors are 16 times smaller still.
Measured against the published equations of motion (Florian's corrected sign
of g), integrated by fine-step RK4, over one control period from 300 random
states (theta anywhere, |theta dot| <= 4 rad/s), the largest errors are
1.7e-8 m, 1.0e-7 rad, 1.6e-7 m/s and 1.2e-6 rad/s with the dry friction off or
the cart sliding. From rest they are 1.3e-7 m, 1.2e-7 rad, 8.1e-6 m/s and
6.6e-6 rad/s: the dry friction, a constraint here, acts as static friction
where mu_c sgn(xdot) chatters. Over 3 s of noisy bang-bang balancing, period by
period, they are 1.5e-8 rad and 8.6e-7 rad/s without friction, 3.0e-7 rad and
2.9e-5 rad/s with it. tests/test_cartpole_physics.py enforces 4e-8 m, 3e-7 rad,
4e-7 m/s and 3e-6 rad/s, and where the cart may be at rest with friction on, the
bound that any friction force in [-mu_c, mu_c] allows (6.3e-7 m, 1.2e-6 rad,
3.0e-5 m/s, 4.7e-5 rad/s).
-->
<mujoco model="cartpole">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>

  <!-- PGS solves the one constraint row (the cart's dry friction) exactly, and
       faster than Newton; a single kinematic tree needs no island discovery -->
  <option timestep="0.02" integrator="RK4" gravity="0 0 -9.8" solver="PGS">
    <flag contact="disable" island="disable"/>
  </option>

  <!-- the scale of the cart-pole, not of its long rails: the renderer's near and
       far planes are in units of the extent -->
  <statistic extent="2" center="0 0 .5"/>

  <!-- frames up to 1920x1080. One light casts shadows, with a 1024 map: each
       shadow-casting light is a whole extra pass, which a software rasteriser
       pays in full, so tasks.cartpole.Physics.render draws shadows only on a GPU
       (the measurements are in tasks/rendering.py) -->
  <visual>
    <global offwidth="1920" offheight="1080"/>
    <headlight ambient=".4 .4 .4" diffuse=".8 .8 .8" specular=".1 .1 .1"/>
    <map znear=".01"/>
    <quality shadowsize="1024"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1=".4 .6 .8" rgb2="0 0 0"
             width="800" height="800" mark="random" markrgb="1 1 1"/>
    <texture name="grid" type="2d" builtin="checker" rgb1=".1 .2 .3" rgb2=".2 .3 .4"
             width="300" height="300" mark="edge" markrgb=".2 .3 .4"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
    <!-- self, effector and target, each with _default and _highlight: the names
         dm_control's reward colouring (Task.visualize_reward) blends between -->
    <material name="self" rgba=".7 .5 .3 1"/>
    <material name="self_default" rgba=".7 .5 .3 1"/>
    <material name="self_highlight" rgba="0 .5 .3 1"/>
    <material name="effector" rgba=".7 .4 .2 1"/>
    <material name="effector_default" rgba=".7 .4 .2 1"/>
    <material name="effector_highlight" rgba="0 .5 .3 1"/>
    <material name="target" rgba=".6 .3 .3 .6"/>
    <material name="target_default" rgba=".6 .3 .3 .6"/>
    <material name="target_highlight" rgba=".3 .6 .3 .6"/>
    <material name="decoration" rgba=".3 .5 .7 1"/>
  </asset>

  <default>
    <geom contype="0" conaffinity="0"/>
  </default>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 5" dir="0 .3 -1" diffuse=".4 .4 .4"
           castshadow="false"/>
    <camera name="fixed" pos="0 -5 1.2" xyaxes="1 0 0 0 0 1"/>
    <geom name="floor" type="plane" size="0 0 .05" material="grid"/>
    <geom name="track_end_left" type="box" pos="-2.4 0 .25" size=".02 .15 .25" material="decoration"/>
    <geom name="track_end_right" type="box" pos="2.4 0 .25" size=".02 .15 .25" material="decoration"/>
    <geom name="goal" type="box" pos="1 0 .001" size=".1 .3 .001" material="target"/>

    <body name="cart" pos="0 0 .5">
      <joint name="slider" type="slide" axis="1 0 0" frictionloss="0.0005"/>
      <inertial pos="0 0 0" mass="1.0" diaginertia=".01 .01 .01"/>
      <geom name="cart" type="box" size=".2 .15 .1" material="self"/>
      <!-- beyond the far plane (50 extents = 100 m) of any camera that sees the cart -->
      <geom name="rail_front" type="capsule" fromto="-1000 -.07 0 1000 -.07 0" size=".02" material="decoration"/>
      <geom name="rail_back" type="capsule" fromto="-1000 .07 0 1000 .07 0" size=".02" material="decoration"/>
      <camera name="tracking" mode="track" pos="0 -3 .8" xyaxes="1 0 0 0 .25 1"/>
      <light name="spot" mode="track" pos="0 -1 3" dir="0 .3 -1" cutoff="40"/>

      <body name="pole" pos="0 -.18 0">
        <joint name="hinge" type="hinge" axis="0 1 0" damping="0.000002"/>
        <inertial pos="0 0 .5" mass="0.1" diaginertia="0.008333333333333333 0.008333333333333333 1e-6"/>
        <geom name="pole" type="capsule" fromto="0 0 0 0 0 1" size=".03" material="effector"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="force" joint="slider" gear="1"/>
  </actuator>
</mujoco>
