<?xml version="1.0"?>
<!-- Lets Drake's PackageMap resolve package://drake_qmpc_models/... to this directory. -->
<package format="2">
  <name>drake_qmpc_models</name>
  <version>0.1.0</version>
  <description>Robot model (URDF with Drake extensions) of the drake_qmpc quadruped.</description>
  <maintainer email="noreply@example.com">drake_qmpc</maintainer>
  <license>BSD-3-Clause</license>
</package>
