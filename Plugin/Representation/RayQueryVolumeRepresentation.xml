<ServerManagerConfiguration>
  <ProxyGroup name="representations">
    <!-- Everything of ParaView's unstructured-grid volume representation (colour and opacity maps,
         scalar choice, unit distance, block selection, ordered compositing in parallel), with our
         subclass as the VTK object and the ray-query mapper's own properties. -->
    <RepresentationProxy name="RayQueryVolumeRepresentation"
      class="vtkRayQueryVolumeRepresentation"
      processes="client|renderserver|dataserver"
      base_proxygroup="representations"
      base_proxyname="UnstructuredGridVolumeRepresentation">
      <Documentation short_help="Volume rendering of mixed-cell unstructured grids by ray queries.">
        Volume rendering of unstructured grids with tetrahedra, pyramids, wedges and hexahedra as
        they are (no tetrahedralisation), by vtkUnstructuredGridVolumeRayQueryMapper: point location
        by Vulkan ray queries (Morrical et al., TVCG 2020).
      </Documentation>

      <!-- The mapper list of the base proxy is filled by its SI class with ParaView's four mappers;
           the subclass registers ours as "Ray Query". Redefining an inherited property needs
           override="1". Hidden: this representation is the ray-query one. -->
      <StringVectorProperty name="SelectMapper"
        command="SetActiveVolumeMapper"
        number_of_elements="1"
        default_values="Ray Query"
        override="1"
        panel_visibility="never">
        <StringListDomain name="list">
          <String value="Ray Query" />
        </StringListDomain>
        <Documentation>The volume mapper: the ray-query mapper.</Documentation>
      </StringVectorProperty>

      <StringVectorProperty name="Method"
        command="SetMethod"
        number_of_elements="1"
        default_values="auto">
        <StringListDomain name="list">
          <String value="auto" />
          <String value="bvh" />
          <String value="rt-bvh" />
          <String value="rep-faces" />
          <String value="shared-faces" />
          <String value="shared-bilinear-faces" />
        </StringListDomain>
        <Documentation>
          Point-location method: bvh (software BVH over cell boxes), rt-bvh (acceleration structure
          over cell boxes), rep-faces, shared-faces, shared-bilinear-faces (cell faces traced by
          rays); auto picks one from the mesh and the Vulkan device.
        </Documentation>
      </StringVectorProperty>

      <IntVectorProperty name="BlendMode"
        command="SetBlendMode"
        number_of_elements="1"
        default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Composite" />
          <Entry value="1" text="Maximum Intensity" />
          <Entry value="2" text="Minimum Intensity" />
          <Entry value="3" text="Average Intensity" />
          <Entry value="4" text="Additive" />
        </EnumerationDomain>
        <Documentation>
          How samples along a ray combine, as in ParaView's image volume representation: compositing,
          the field's maximum or minimum, its opacity-weighted average, or its sum.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="Shade"
        command="SetShade"
        number_of_elements="1"
        default_values="0">
        <BooleanDomain name="bool" />
        <Documentation>
          Shade the composite image by the gradient of the interpolated field in each cell, as
          ParaView's image volume representation shades (headlight; the volume property's ambient,
          diffuse and specular coefficients).
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="Cropping"
        command="SetCropping"
        number_of_elements="1"
        default_values="0">
        <BooleanDomain name="bool" />
        <Documentation>
          Render only the part of the mesh inside the box of Cropping Region Planes, as the cropping of
          ParaView's image volume representation.
        </Documentation>
      </IntVectorProperty>

      <DoubleVectorProperty name="CroppingRegionPlanes"
        command="SetCroppingRegionPlanes"
        number_of_elements="6"
        default_values="0 1 0 1 0 1">
        <Documentation>
          The cropping box: x min, x max, y min, y max, z min, z max, in world coordinates.
        </Documentation>
      </DoubleVectorProperty>

      <IntVectorProperty name="UseGradientOpacity"
        command="SetUseGradientOpacity"
        number_of_elements="1"
        default_values="0">
        <BooleanDomain name="bool" />
        <Documentation>
          Multiply each sample's attenuation by Gradient Opacity Function of the field's gradient
          magnitude in its cell (per mean cell size, over a quarter of the scalar range).
        </Documentation>
      </IntVectorProperty>

      <ProxyProperty name="GradientOpacityFunction"
        command="SetGradientOpacityFunction">
        <ProxyGroupDomain name="groups">
          <Group name="piecewise_functions" />
        </ProxyGroupDomain>
        <Documentation>
          The gradient opacity function (a piecewise function over the gradient argument, 0 to 1).
        </Documentation>
      </ProxyProperty>

      <DoubleVectorProperty name="SampleDistance"
        command="SetSampleDistance"
        number_of_elements="1"
        default_values="0">
        <DoubleRangeDomain name="range" min="0" />
        <Documentation>
          Distance between samples along a ray, in world units; 0: half the mean cell size.
        </Documentation>
      </DoubleVectorProperty>

      <IntVectorProperty name="AdaptiveBlockSize"
        command="SetAdaptiveBlockSize"
        number_of_elements="1"
        default_values="16"
        panel_visibility="advanced">
        <IntRangeDomain name="range" min="1" max="64" />
        <Documentation>
          Adaptive sampling, coarse to fine: rays through the corners of blocks of AdaptiveBlockSize pixels
          first; blocks whose corner colours agree to AdaptiveTolerance are interpolated, the others split
          in four and refined, down to single pixels. 1: every pixel traced (the full-quality image; in
          parallel every pixel is traced anyway).
        </Documentation>
      </IntVectorProperty>

      <DoubleVectorProperty name="AdaptiveTolerance"
        command="SetAdaptiveTolerance"
        number_of_elements="1"
        default_values="0.1"
        panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>
          The largest difference of a block's corner colours (any premultiplied channel, 0 to 1) that
          adaptive sampling interpolates across.
        </Documentation>
      </DoubleVectorProperty>
    </RepresentationProxy>

    <!-- "Ray Query Volume" in the representation list of unstructured grids, as Surface LIC adds
         "Surface LIC": a sub-representation whose common properties follow the surface and volume
         representations' (colouring, colour and opacity maps, unit distance, ...). -->
    <Extension name="UnstructuredGridRepresentation">
      <RepresentationType subproxy="RayQueryVolumeRepresentation" text="Ray Query Volume" />
      <SubProxy>
        <Proxy name="RayQueryVolumeRepresentation"
          proxygroup="representations" proxyname="RayQueryVolumeRepresentation" />
        <ShareProperties subproxy="SurfaceRepresentation">
          <Exception name="Input" />
          <Exception name="Visibility" />
        </ShareProperties>
        <ShareProperties subproxy="VolumeRepresentation">
          <Exception name="Input" />
          <Exception name="Visibility" />
          <Exception name="SelectMapper" />
        </ShareProperties>
        <ExposedProperties>
          <PropertyGroup label="Ray Query Volume">
            <Property name="Method" />
            <Property name="BlendMode" />
            <Property name="Shade" />
            <Property name="Cropping" />
            <Property name="CroppingRegionPlanes" />
            <Property name="UseGradientOpacity" />
            <Property name="GradientOpacityFunction" />
            <Property name="SampleDistance" />
            <Property name="AdaptiveBlockSize" />
            <Property name="AdaptiveTolerance" />
            <Hints>
              <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                property="Representation" value="Ray Query Volume" />
            </Hints>
          </PropertyGroup>
        </ExposedProperties>
      </SubProxy>
    </Extension>
  </ProxyGroup>
</ServerManagerConfiguration>
