<?xml version="1.0" encoding="UTF-8"?>
<!-- msml alphabet: scene element `displacedPointsConstraint` (category constraint). -->
<msml:element xmlns:msml="http://sfb125.de/msml" name="displacedPointsConstraint" category="constraint" quantity="single">
    <description>Prescribed displacement at points given by coordinates (matched to mesh nodes by the exporter): one vector for all points or one per point.</description>
    <parameters>
        <arg name="points" physical="vector.float" logical="Position">
            <meta key="doc" value="Point coordinates x y z ... [mm]."/>
        </arg>
        <arg name="displacements" physical="vector.float" logical="Displacement">
            <meta key="doc" value="Displacements [mm]: 3 values (shared) or 3 per point."/>
        </arg>
    </parameters>
</msml:element>
