<ServerManagerConfiguration>
  <ProxyGroup name="filters">
    <!-- vtkRayQueryProbeFilter (Mapper/): a vtkProbeFilter whose points are located by ray queries.
         Two inputs, as ParaView's "Resample With Dataset": Input gives the points (and the output's
         structure), Source the unstructured grid whose arrays are sampled there. Its ClientServer
         bindings come with the plugin (Plugin/CMakeLists.txt). -->
    <SourceProxy name="RayQueryProbe" class="vtkRayQueryProbeFilter" label="Ray Query Probe">
      <Documentation short_help="Sample an unstructured grid's arrays at the points of a dataset, by ray queries.">
        Samples every point and cell array of Source (an unstructured grid, or a composite dataset of
        them, merged) at the points of Input, locating the points with Vulkan ray queries (one of the
        methods of Morrical et al., TVCG 2020). The output has Input's structure, the interpolated
        arrays and vtkValidPointMask, as vtkProbeFilter and Resample With Dataset give them.
        In parallel each rank probes the part of Source it holds.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups">
          <Group name="sources" />
          <Group name="filters" />
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type">
          <DataType value="vtkDataSet" />
        </DataTypeDomain>
        <Documentation>The dataset whose points are probed (the output has its structure).</Documentation>
      </InputProperty>
      <InputProperty name="Source" command="SetSourceConnection">
        <ProxyGroupDomain name="groups">
          <Group name="sources" />
          <Group name="filters" />
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type" composite_data_supported="1">
          <DataType value="vtkDataSet" />
        </DataTypeDomain>
        <Documentation>
          The unstructured grid whose arrays are sampled (other datasets are probed by vtkProbeFilter's
          own path).
        </Documentation>
      </InputProperty>
      <StringVectorProperty name="Method" command="SetMethod" number_of_elements="1" default_values="auto">
        <StringListDomain name="list">
          <String value="auto" />
          <String value="bvh" />
          <String value="rt-bvh" />
          <String value="rep-faces" />
          <String value="shared-faces" />
          <String value="shared-bilinear-faces" />
          <String value="host" />
          <String value="reference" />
        </StringListDomain>
        <Documentation>
          Point-location method; auto is host where the only Vulkan device is a CPU (or there is none)
          and bvh on a GPU (the fastest measured there); host locates exactly on the CPU's threads
          (no Vulkan), reference is the single-threaded CPU reference (double precision, no Vulkan).
        </Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="PassPointArrays" command="SetPassPointArrays" number_of_elements="1"
        default_values="0" panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>Pass Input's point arrays to the output.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="PassCellArrays" command="SetPassCellArrays" number_of_elements="1"
        default_values="0" panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>Pass Input's cell arrays to the output.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="PassFieldArrays" command="SetPassFieldArrays" number_of_elements="1"
        default_values="1" panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>Pass Input's field arrays to the output.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="CategoricalData" command="SetCategoricalData" number_of_elements="1"
        default_values="0" panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>Take point arrays from the nearest point of the cell instead of interpolating.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="ComputeCellIds" command="SetComputeCellIds" number_of_elements="1"
        default_values="0" panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>Add vtkCellId, the id of the Source cell holding each point (-1 outside).</Documentation>
      </IntVectorProperty>
      <Hints>
        <ShowInMenu category="Ray Query" />
      </Hints>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
