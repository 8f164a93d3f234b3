<?xml version="1.0" encoding="UTF-8"?>
<!-- E005: two steps with one name -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <environment>
        <simulation>
            <step name="s1" dt="0.1" iterations="1"/>
            <step name="s1" dt="0.1" iterations="1"/>
        </simulation>
    </environment>
</msml:msml>
