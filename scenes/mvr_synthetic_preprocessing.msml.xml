<msml:msml xmlns:msml="http://sfb125.de/msml">
    <!-- Draft (msml-mvr): the MVR preprocessing chain on the synthetic valve and ring, no patient files needed.
         The full simulation scene (scenes/mvr_synthetic.msml.xml) adds the scene/environment parts. -->
    <workflow>
        <SyntheticMitralValve id="aSyntheticValve" surfaceFilename="syntheticValve.vtp"
                              commissuralWidth="34" apDiameter="28" saddleHeight="6"
                              anteriorLeafletLength="23" posteriorLeafletLength="14"/>
        <SyntheticAnnuloplastyRing id="aSyntheticRing" ringFilename="syntheticRing.vtp" size="32" saddle="true"/>

        <SurfaceToVoxelDataOperator id="aSurfaceToVoxelsOperator" surfaceMesh="${aSyntheticValve.surface}"
                                    targetImageFilename="mvImage.vti" accuracy_level="10" smoothing="1"/>
        <vtkMarchingCube id="aVoxelToContourOperator" image="${aSurfaceToVoxelsOperator}"
                         outFilename="mvVolumeSurface.vtk" isoValue="90"/>
        <CGALMeshVolumeFromSurface id="aVolumeMesher" meshFilename="mvVolumeMesh3D.vtk"
                                   surfaceMesh="${aVoxelToContourOperator}"
                                   preserveFeatures="false" facetAngle="20" facetSize="0.4" facetDistance="0.3"
                                   cellRadiusEdgeRatio="3" cellSize="0.4" odt="false" lloyd="false" pertube="false"
                                   exude="false"/>

        <vtuToHf3inpIncMVmatIDsProducer id="aVtuToHf3inpIncMVmatIDsProducer"
                                        volume="${aVolumeMesher}" surface="${aSyntheticValve.surface}"/>
        <mvGeometryAnalytics id="anMvGeometryAnalyzer" surface="${aVolumeMesher}" ring="${aSyntheticRing.ring}"
                             segmentation="${aSyntheticValve.surface}"/>
        <mvrBCdataProducer id="aBCdataForMVRsimProducer" volumeMesh="${aVolumeMesher}"
                           surfaceMesh="${aSyntheticValve.surface}" ring="${aSyntheticRing.ring}"/>
        <mvrBCdataExtender id="aBCdataForMVRsimExtender" volumeMesh="${aVolumeMesher}"
                           surfaceMesh="${aSyntheticValve.surface}" annulusClearance="2"/>
    </workflow>
</msml:msml>
