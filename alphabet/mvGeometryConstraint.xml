<?xml version="1.0" encoding="UTF-8"?>
<!-- msml alphabet: scene element `mvGeometryConstraint` (category constraint). -->
<msml:element xmlns:msml="http://sfb125.de/msml" name="mvGeometryConstraint" category="constraint" quantity="single">
    <description>Mitral valve geometry for the exporter: the annulus upper mid point and the annulus radius as [x, y, z, r]. Not a physical constraint.</description>
    <parameters>
        <arg name="mvGeometry" physical="vector.float">
            <meta key="doc" value="Four floats x y z r [mm] from mvGeometryAnalytics."/>
        </arg>
    </parameters>
</msml:element>
