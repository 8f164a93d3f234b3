<?xml version="1.0" encoding="UTF-8"?>
<!-- E015: two tasks with the same id -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1"/>
        <TestSource id="src" scale="2"/>
    </workflow>
</msml:msml>
