<?xml version="1.0" encoding="UTF-8"?>
<!-- E004: a step needs dt -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <environment>
        <simulation>
            <step name="s1" iterations="10"/>
        </simulation>
    </environment>
</msml:msml>
