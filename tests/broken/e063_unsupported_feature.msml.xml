<?xml version="1.0" encoding="UTF-8"?>
<!-- E063: hiflow3 runs on the CPU only -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <scene>
        <object id="o"/>
    </scene>
    <environment>
        <solver linearSolver="CG" processingUnit="GPU"/>
    </environment>
</msml:msml>
