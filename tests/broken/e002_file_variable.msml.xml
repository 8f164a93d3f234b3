<?xml version="1.0" encoding="UTF-8"?>
<!-- E002: the <file> variable form of the paper is not supported -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <variables>
        <file name="seg" location="seg.vtp"/>
    </variables>
</msml:msml>
