<?xml version="1.0" encoding="UTF-8"?>
<!-- E052: file name from a value computed at run time -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1"/>
        <TestVtuConsumer id="c" volume="${src}" surfaceFile="${src.values}.vtp"/>
    </workflow>
</msml:msml>
