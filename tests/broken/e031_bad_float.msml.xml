<?xml version="1.0" encoding="UTF-8"?>
<!-- E031: garbage for a float -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="abc"/>
    </workflow>
</msml:msml>
