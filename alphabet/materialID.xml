<?xml version="1.0" encoding="UTF-8"?>
<!-- msml alphabet: scene element `materialID` (category material). -->
<msml:element xmlns:msml="http://sfb125.de/msml" name="materialID" category="material" quantity="single">
    <description>Material id written for the tetrahedra of the region (HiFlow3 mesh material numbers).</description>
    <parameters>
        <arg name="matID" physical="vector.int" default="-1">
            <meta key="doc" value="Material id(s) of the region; the mitral valve tissue uses 10."/>
        </arg>
    </parameters>
</msml:element>
