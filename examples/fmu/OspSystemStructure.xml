<?xml version="1.0" encoding="utf-8"?>
<!-- Two cranes side by side on the Open Simulation Platform (libcosim):
     a rigid one (K0W0J0) and a flexible one (K2W2J2), both with a hanging load
     and the base heave of the paper's eq. (38); 10 ms communication step.
     Run with examples/fmu/run_with_libcosim.py, which also closes a hoist loop. -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.01</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="crane_rigid" source="OffshoreCrane.fmu" stepSize="0.01">
      <InitialValues>
        <InitialValue variable="discretization"><String value="K0W0J0"/></InitialValue>
        <InitialValue variable="load_start"><String value="hanging"/></InitialValue>
        <InitialValue variable="hanging_rope_length"><Real value="20.0"/></InitialValue>
        <InitialValue variable="base_motion"><String value="paper_eq38"/></InitialValue>
        <InitialValue variable="hoist_drive"><String value="kinematic"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="crane_flexible" source="OffshoreCrane.fmu" stepSize="0.01">
      <InitialValues>
        <InitialValue variable="discretization"><String value="K2W2J2"/></InitialValue>
        <InitialValue variable="load_start"><String value="hanging"/></InitialValue>
        <InitialValue variable="hanging_rope_length"><Real value="20.0"/></InitialValue>
        <InitialValue variable="base_motion"><String value="paper_eq38"/></InitialValue>
        <InitialValue variable="hoist_drive"><String value="kinematic"/></InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
</OspSystemStructure>
