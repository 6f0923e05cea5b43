"""robostar_sim: MuJoCo torque-PD tracking of the G1 and the real-hardware bridge."""

__all__: list[str] = []
