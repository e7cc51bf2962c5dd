<?xml version="1.0" encoding="UTF-8"?>
<component type="desktop-application">
  <id>org.dc3dcd.studio</id>
  <metadata_license>CC0-1.0</metadata_license>
  <name>dc3dcd studio</name>
  <summary>Unsupervised 3D change detection between two airborne LiDAR epochs</summary>
  <description>
    <p>
      dc3dcd finds and names changes between two airborne LiDAR point clouds of the same area
      without labelled training data (DC3DCD: deep clustering of a KPConv change-segmentation
      network). The studio shows both epochs side by side, trains and predicts, lets the analyst
      name the clusters, and exports a change map as LAS.
    </p>
    <p>The package also installs the dc3dcd command line, which runs every step headless.</p>
  </description>
  <launchable type="desktop-id">dc3dcd-studio.desktop</launchable>
  <provides>
    <binary>dc3dcd-studio</binary>
    <binary>dc3dcd</binary>
  </provides>
  <categories>
    <category>Science</category>
    <category>Geoscience</category>
  </categories>
  <releases>
    <release version="0.1.0" date="2026-12-16"/>
  </releases>
  <content_rating type="oars-1.1"/>
</component>
