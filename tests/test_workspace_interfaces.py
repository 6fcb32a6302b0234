"""The generated rms_msgs Python types survive a PlanTrajectory call between two nodes.

This checks the interface build (rosidl Python types, Fast DDS serialisation of nested
arrays) independently of the planner: a server node answers from the request's contents,
the client checks every field came through.
"""

from __future__ import annotations

import threading
from itertools import pairwise

import rclpy
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Vector3
from rclpy.executors import MultiThreadedExecutor
from rms_msgs.msg import MotionReference, PlannerOptions, PlanReport
from rms_msgs.srv import PlanTrajectory
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

JOINTS = ["joint_a1", "joint_a2", "joint_a3", "joint_a4", "joint_a5", "joint_a6", "joint_e1"]


def _echo(request: PlanTrajectory.Request, response: PlanTrajectory.Response):
    ref = request.reference
    response.success = True
    response.message = f"{len(ref.specific_force)} samples, solver {request.options.solver}"
    traj = JointTrajectory()
    traj.header = ref.header
    traj.joint_names = list(JOINTS)
    for i, force in enumerate(ref.specific_force):
        ns = round(i * ref.sample_period_s * 1e9)
        point = JointTrajectoryPoint(
            positions=[force.x, force.y, force.z, 0.0, 0.0, 0.0, -5.5],
            velocities=[0.0] * 7,
            accelerations=[ref.angular_velocity[i].z] * 7,
            time_from_start=Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000),
        )
        traj.points.append(point)
    response.trajectory = traj
    report = PlanReport(success=True, status="echo", iterations=3, joint_names=list(JOINTS))
    report.alpha = request.options.alpha
    report.peak_velocity_use = [0.5] * 7
    report.rms_specific_force = [0.1, 0.2, 0.3]
    response.report = report
    return response


def test_plan_trajectory_round_trip_between_two_nodes(rclpy_context: None) -> None:
    server = rclpy.create_node("rms_test_echo_planner")
    client_node = rclpy.create_node("rms_test_client")
    executor = MultiThreadedExecutor(num_threads=2)
    try:
        server.create_service(PlanTrajectory, "plan_trajectory", _echo)
        client = client_node.create_client(PlanTrajectory, "plan_trajectory")
        executor.add_node(server)
        executor.add_node(client_node)
        spinner = threading.Thread(target=executor.spin, daemon=True)
        spinner.start()
        assert client.wait_for_service(timeout_sec=10.0)

        request = PlanTrajectory.Request()
        request.reference = MotionReference(sample_period_s=0.012)
        request.reference.header.frame_id = "occupant_head"
        n = 250
        request.reference.specific_force = [Vector3(x=0.01 * i, y=-0.5, z=9.81) for i in range(n)]
        request.reference.angular_velocity = [Vector3(x=0.0, y=0.0, z=1e-3 * i) for i in range(n)]
        request.options = PlannerOptions(discretisation=PlannerOptions.DISCRETISATION_BSPLINE)
        assert request.options.alpha == 0.3 and request.options.gamma == 0.8
        assert request.options.solver == "auto" and request.options.bspline_knots == 21

        future = client.call_async(request)
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        assert done.wait(timeout=20.0), "no response within 20 s"
        response = future.result()

        assert response.success
        assert response.message == "250 samples, solver auto"
        traj = response.trajectory
        assert traj.header.frame_id == "occupant_head"
        assert list(traj.joint_names) == JOINTS
        assert len(traj.points) == n
        stamps = [p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in traj.points]
        assert all(b > a for a, b in pairwise(stamps))
        assert abs(stamps[-1] - (n - 1) * 0.012) < 1e-9
        assert traj.points[100].positions[0] == 1.0
        assert abs(traj.points[100].accelerations[6] - 0.1) < 1e-12
        assert response.report.alpha == 0.3
        assert list(response.report.rms_specific_force) == [0.1, 0.2, 0.3]
        assert list(response.report.peak_velocity_use) == [0.5] * 7
    finally:
        executor.shutdown()
        server.destroy_node()
        client_node.destroy_node()
