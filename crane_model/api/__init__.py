"""The model API: a crane spec (``spec``) compiled into an immutable model (``discretization``,
``equivalent_pedestal``, ``compile``, ``model``), and the simulator that runs it (``simulate``: the
set-up and the steps by the kernels, a failed set-up in the words of ``setup_messages``) from one
flat parameter mapping (``build``), with what runs of it share: ``scenarios``, ``slices``,
``metrics``, ``modal``, ``run_record``, ``base_pose``, the guarded file reader ``files`` and the
native FMU's door into the kernels (``native_entry``). The reference forms the compiled kernels are
checked against are here too (``dynamics_reference``, ``integrators``). It imports the kernels and
the vocabulary (``crane_model.signals``, ``errors``) and nothing above: the domains
(``crane_model.sea``), the applications (``crane_model.apps``) and the adapters (``fmu``,
``ros2_node``) build on it.
"""
