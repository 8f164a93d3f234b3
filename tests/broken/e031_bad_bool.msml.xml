<?xml version="1.0" encoding="UTF-8"?>
<!-- E031: a bool that is neither 1/0/true/false/yes/no/on/off -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1" flag="maybe"/>
    </workflow>
</msml:msml>
