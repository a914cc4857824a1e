<?xml version="1.0"?>
<package format="2">
  <name>pingpong_models</name>
  <version>0.1.0</version>
  <description>
    Models of the pingpong project: a humanoid torso with a seven-DoF right arm holding a
    table-tennis paddle, and the regulation table with its net.
  </description>
  <maintainer email="pingpong@example.com">pingpong</maintainer>
  <license>BSD-3-Clause</license>
</package>
