<?xml version="1.0" encoding="UTF-8"?>
<!-- msml alphabet: scene element `displacementConstraint` (category constraint). -->
<msml:element xmlns:msml="http://sfb125.de/msml" name="displacementConstraint" category="constraint" quantity="single">
    <description>Prescribed displacement at the listed nodes: one vector for all nodes, or one vector per node.</description>
    <parameters>
        <arg name="indices" physical="vector.int" logical="IndexSet">
            <meta key="doc" value="Indices of the displaced nodes."/>
        </arg>
        <arg name="displacement" physical="vector.float" logical="Displacement">
            <meta key="doc" value="Displacement [mm]: 3 values (shared) or 3 per node."/>
        </arg>
    </parameters>
</msml:element>
