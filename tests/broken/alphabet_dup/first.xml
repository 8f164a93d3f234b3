<msml:element xmlns:msml="http://sfb125.de/msml" name="testDuplicate" category="material">
    <parameters><arg name="a" physical="float" default="1"/></parameters>
</msml:element>
