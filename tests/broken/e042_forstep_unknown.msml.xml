<?xml version="1.0" encoding="UTF-8"?>
<!-- E042: forStep names no step -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <scene>
        <object id="o">
            <constraints>
                <constraint name="c" forStep="${s2}">
                    <fixedConstraint indices="1"/>
                </constraint>
            </constraints>
        </object>
    </scene>
    <environment><simulation><step name="s1" dt="0.1" iterations="2"/></simulation></environment>
</msml:msml>
