<?xml version="1.0" encoding="UTF-8"?>
<!-- E002: a section that MSML does not have -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <scenes/>
</msml:msml>
