<?xml version="1.0" encoding="UTF-8"?>
<!-- msml alphabet: scene element `displacement` (category output). -->
<msml:element xmlns:msml="http://sfb125.de/msml" name="displacement" category="output" quantity="single">
    <description>Request for the displacement field of the object over time; its id names the result series.</description>
    <parameters>
        <arg name="timestep" physical="vector.float" logical="Displacement" default="1">
            <meta key="doc" value="Output time step selector."/>
        </arg>
    </parameters>
</msml:element>
