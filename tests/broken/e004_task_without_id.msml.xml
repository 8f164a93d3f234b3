<?xml version="1.0" encoding="UTF-8"?>
<!-- E004: a task needs an id -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource scale="1"/>
    </workflow>
</msml:msml>
