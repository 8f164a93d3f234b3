<!-- Same name as first.xml: must be reported naming both files. -->
<msml:element xmlns:msml="http://sfb125.de/msml" name="testDuplicate" category="material">
    <parameters><arg name="b" physical="float" default="2"/></parameters>
</msml:element>
