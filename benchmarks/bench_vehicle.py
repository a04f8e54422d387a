"""Vehicle throughput: 10 ms communication steps per second, Python model vs FMU (FMPy)."""

from vehicle.factory import make_vehicle
from vehicle.throughput import steps_per_second

SIM_SECONDS = 20.0


def main() -> None:
    for kind in ("twotrack", "twotrack-fmu"):
        vehicle = make_vehicle(kind)
        try:
            rate = steps_per_second(vehicle, SIM_SECONDS)
        finally:
            vehicle.close()
        print(f"{kind:14s} {rate:10.0f} steps/s  ({rate * 0.01:6.1f} x real time at 10 ms steps)")


if __name__ == "__main__":
    main()
