<?xml version="1.0" encoding="UTF-8"?>
<!-- E040: two tasks feeding each other -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestFilter id="a" mesh="${b}"/>
        <TestFilter id="b" mesh="${a}"/>
    </workflow>
</msml:msml>
