<?xml version="1.0" encoding="UTF-8"?>
<!-- E035: run with --strict -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <scene>
        <object id="o">
            <material>
                <region id="r">
                    <mass name="stdMass" massDensity="1.0"/>
                </region>
            </material>
        </object>
    </scene>
</msml:msml>
