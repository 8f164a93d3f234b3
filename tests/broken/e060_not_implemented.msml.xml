<?xml version="1.0" encoding="UTF-8"?>
<!-- E060: operator in the alphabet but not in this build (test operators never are) -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1"/>
    </workflow>
</msml:msml>
