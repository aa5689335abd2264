<?xml version="1.0"?>
<!-- Declares the repository as the package 'twincal' so that package://twincal/... mesh URIs
     resolve from any clone location. -->
<package format="3">
  <name>twincal</name>
  <version>0.1.0</version>
  <description>Robot-arm kinematic calibration with a Bullet digital twin and Gaussian processes.</description>
  <maintainer email="twincal@example.invalid">twincal developers</maintainer>
  <license>MIT</license>
</package>
