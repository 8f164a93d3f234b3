<?xml version="1.0" encoding="UTF-8"?>
<!-- msml alphabet: scene element `corotatedElasticMaterial` (category material). -->
<msml:element xmlns:msml="http://sfb125.de/msml" name="corotatedElasticMaterial" category="material" quantity="single">
    <description>Co-rotational elastic material: linear elasticity in a frame rotating with each element, for large rotations with small strains.</description>
    <parameters>
        <arg name="youngModulus" physical="float" logical="Scalar" default="3000">
            <meta key="doc" value="Young modulus E [kPa]."/>
        </arg>
        <arg name="poissonRatio" physical="float" logical="Scalar" default="0.3">
            <meta key="doc" value="Poisson ratio nu, 0 &lt;= nu &lt; 0.5."/>
        </arg>
    </parameters>
</msml:element>
