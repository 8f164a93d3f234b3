<?xml version="1.0" encoding="UTF-8"?>
<!-- msml alphabet: scene element `pointwiseForceConstraint` (category constraint). -->
<msml:element xmlns:msml="http://sfb125.de/msml" name="pointwiseForceConstraint" category="constraint" quantity="single">
    <description>Pointwise Neumann condition: a force vector at each of the given surface points (e.g. chordae pull).</description>
    <parameters>
        <arg name="points" physical="vector.float" logical="Position">
            <meta key="doc" value="Point coordinates x y z ... [mm]."/>
        </arg>
        <arg name="forces" physical="vector.float" logical="Force">
            <meta key="doc" value="Force vectors, 3 per point (direction and magnitude)."/>
        </arg>
    </parameters>
</msml:element>
