<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>WireWorkbench</name>
  <description>Wire sculptures from 3D shapes and line drawings: planar-rod structures that assemble without connectors (Miguel et al. 2016) and machine-bendable wires with tuned bend points (Tune-It, Wu et al. 2024), exported to DIY wire benders.</description>
  <version>0.1.0</version>
  <date>2026-12-14</date>
  <maintainer email="wirewb@example.org">WireWorkbench developers</maintainer>
  <license file="LICENSE">LGPL-2.1-or-later</license>
  <url type="repository" branch="main">https://github.com/wirewb/WireWorkbench</url>
  <icon>resources/icons/WireWorkbench.svg</icon>
  <content>
    <workbench>
      <name>WireWorkbench</name>
      <classname>WireWorkbench</classname>
      <subdirectory>./</subdirectory>
      <freecadmin>0.20.0</freecadmin>
      <python>numpy</python>
      <python>scipy</python>
      <python>nlopt</python>
      <python>serial</python>
    </workbench>
  </content>
</package>
