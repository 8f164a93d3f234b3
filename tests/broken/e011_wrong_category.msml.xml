<?xml version="1.0" encoding="UTF-8"?>
<!-- E011: a constraint element inside a material region -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <scene>
        <object id="o">
            <material>
                <region id="r">
                    <fixedConstraint indices="1 2"/>
                </region>
            </material>
        </object>
    </scene>
</msml:msml>
