<?xml version="1.0" encoding="UTF-8"?>
<!-- msml alphabet: scene element `fixedConstraint` (category constraint). -->
<msml:element xmlns:msml="http://sfb125.de/msml" name="fixedConstraint" category="constraint" quantity="single">
    <description>Zero displacement (clamped) at the listed nodes.</description>
    <parameters>
        <arg name="indices" physical="vector.int" logical="IndexSet">
            <meta key="doc" value="Indices of the clamped nodes, separated by spaces or commas."/>
        </arg>
    </parameters>
</msml:element>
