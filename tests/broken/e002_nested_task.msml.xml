<?xml version="1.0" encoding="UTF-8"?>
<!-- E002: tasks may not nest -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1">
            <TestSource id="inner" scale="2"/>
        </TestSource>
    </workflow>
</msml:msml>
