<?xml version="1.0" encoding="UTF-8"?>
<!-- E023: the task has no such output -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1"/>
        <TestVtuConsumer id="c" volume="${src.volume}"/>
    </workflow>
</msml:msml>
