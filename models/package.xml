<?xml version="1.0"?>
<package format="2">
  <name>impact_drake_models</name>
  <version>0.1.0</version>
  <description>Panda arm with an impact tool, and a compliant wall, for impact_drake.</description>
  <maintainer email="impact-drake@example.org">impact_drake</maintainer>
  <license>BSD-3-Clause (models); Apache-2.0 (Panda meshes, generated from example-robot-data)</license>
</package>
