<?xml version="1.0" encoding="UTF-8"?>
<!-- E031: dt must be a positive number -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <environment>
        <simulation>
            <step name="s1" dt="fast" iterations="10"/>
        </simulation>
    </environment>
</msml:msml>
