<?xml version="1.0" encoding="UTF-8"?>
<!-- W035: mass@name of the sample -->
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
