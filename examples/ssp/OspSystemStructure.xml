<?xml version="1.0" encoding="utf-8"?>
<!-- the crane on its vessel, coupled two-way: written by fmu/vessel_build.py -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.01</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="crane" source="OffshoreCrane.fmu" stepSize="0.01">
      <InitialValues>
        <InitialValue variable="base_motion"><String value="input"/></InitialValue>
        <InitialValue variable="load_start"><String value="hanging"/></InitialValue>
        <InitialValue variable="load_mass"><Real value="10000.0"/></InitialValue>
        <InitialValue variable="hanging_rope_length"><Real value="30.0"/></InitialValue>
        <InitialValue variable="initial_boom_angle"><Real value="0.5236"/></InitialValue>
        <InitialValue variable="initial_slew_angle"><Real value="0.0"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="vessel" source="Vessel.fmu" stepSize="0.01">
      <InitialValues>
        <InitialValue variable="vessel"><String value="crane_vessel"/></InitialValue>
        <InitialValue variable="hs"><Real value="2.0"/></InitialValue>
        <InitialValue variable="tp"><Real value="9.0"/></InitialValue>
        <InitialValue variable="heading"><Real value="2.0944"/></InitialValue>
        <InitialValue variable="seed"><Integer value="1"/></InitialValue>
        <InitialValue variable="ballast_force_local_x"><Real value="0.0"/></InitialValue>
        <InitialValue variable="ballast_force_local_y"><Real value="0.0"/></InitialValue>
        <InitialValue variable="ballast_force_local_z"><Real value="-2387543.5"/></InitialValue>
        <InitialValue variable="ballast_torque_local_x"><Real value="0.0"/></InitialValue>
        <InitialValue variable="ballast_torque_local_y"><Real value="9292903.9"/></InitialValue>
        <InitialValue variable="ballast_torque_local_z"><Real value="0.0"/></InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
    <VariableConnection><Variable simulator="vessel" name="base_x"/><Variable simulator="crane" name="base_x"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_x_dot"/><Variable simulator="crane" name="base_x_dot"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_x_ddot"/><Variable simulator="crane" name="base_x_ddot"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_y"/><Variable simulator="crane" name="base_y"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_y_dot"/><Variable simulator="crane" name="base_y_dot"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_y_ddot"/><Variable simulator="crane" name="base_y_ddot"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_z"/><Variable simulator="crane" name="base_z"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_z_dot"/><Variable simulator="crane" name="base_z_dot"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_z_ddot"/><Variable simulator="crane" name="base_z_ddot"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_roll"/><Variable simulator="crane" name="base_roll"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_roll_dot"/><Variable simulator="crane" name="base_roll_dot"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_roll_ddot"/><Variable simulator="crane" name="base_roll_ddot"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_pitch"/><Variable simulator="crane" name="base_pitch"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_pitch_dot"/><Variable simulator="crane" name="base_pitch_dot"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_pitch_ddot"/><Variable simulator="crane" name="base_pitch_ddot"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_yaw"/><Variable simulator="crane" name="base_yaw"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_yaw_dot"/><Variable simulator="crane" name="base_yaw_dot"/></VariableConnection>
    <VariableConnection><Variable simulator="vessel" name="base_yaw_ddot"/><Variable simulator="crane" name="base_yaw_ddot"/></VariableConnection>
    <VariableConnection><Variable simulator="crane" name="base_force_local_x"/><Variable simulator="vessel" name="base_force_local_x"/></VariableConnection>
    <VariableConnection><Variable simulator="crane" name="base_force_local_y"/><Variable simulator="vessel" name="base_force_local_y"/></VariableConnection>
    <VariableConnection><Variable simulator="crane" name="base_force_local_z"/><Variable simulator="vessel" name="base_force_local_z"/></VariableConnection>
    <VariableConnection><Variable simulator="crane" name="base_torque_local_x"/><Variable simulator="vessel" name="base_torque_local_x"/></VariableConnection>
    <VariableConnection><Variable simulator="crane" name="base_torque_local_y"/><Variable simulator="vessel" name="base_torque_local_y"/></VariableConnection>
    <VariableConnection><Variable simulator="crane" name="base_torque_local_z"/><Variable simulator="vessel" name="base_torque_local_z"/></VariableConnection>
  </Connections>
</OspSystemStructure>
