//! The `ros2msg` schemas of the types this tool writes, as `ros2 bag record` stores them: the
//! type's own definition, then each type it depends on after a line of 80 `=` and a
//! `MSG: pkg/Name` line, so that a reader (`ros2 bag`, Foxglove, Rerun) can decode the CDR
//! without the message packages installed.

/// Every type the simulator, the analysis export and the test kit write or depend on, with its
/// fields (default values and constants included where ROS defines them), in `ros2msg` syntax
/// with fully qualified type names.
const DEFINITIONS: &[(&str, &str)] = &[
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"),
    ("std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id\n"),
    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"),
    ("geometry_msgs/Pose", "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n"),
    ("geometry_msgs/PoseWithCovariance", "geometry_msgs/Pose pose\nfloat64[36] covariance\n"),
    ("geometry_msgs/Twist", "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n"),
    ("geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist twist\nfloat64[36] covariance\n"),
    ("geometry_msgs/PoseStamped", "std_msgs/Header header\ngeometry_msgs/Pose pose\n"),
    // Not written by the simulator: the test kit's goals and AMCL poses (src/testkit).
    (
        "geometry_msgs/PoseWithCovarianceStamped",
        "std_msgs/Header header\ngeometry_msgs/PoseWithCovariance pose\n",
    ),
    (
        "nav_msgs/Odometry",
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n\
         geometry_msgs/TwistWithCovariance twist\n",
    ),
    (
        "sensor_msgs/Imu",
        "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n\
         geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n\
         geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n",
    ),
    (
        "sensor_msgs/LaserScan",
        "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\n\
         float32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\n\
         float32[] ranges\nfloat32[] intensities\n",
    ),
    // The analysis export (src/export): one number per topic, and the health as diagnostics.
    ("std_msgs/Float64", "float64 data\n"),
    // The alarm a robot acts on (`monitor`'s `/robot_vitals/alarm`).
    ("std_msgs/Bool", "bool data\n"),
    ("diagnostic_msgs/KeyValue", "string key\nstring value\n"),
    (
        "diagnostic_msgs/DiagnosticStatus",
        "byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\nbyte level\nstring name\nstring message\n\
         string hardware_id\ndiagnostic_msgs/KeyValue[] values\n",
    ),
    (
        "diagnostic_msgs/DiagnosticArray",
        "std_msgs/Header header\ndiagnostic_msgs/DiagnosticStatus[] status\n",
    ),
];

const SEPARATOR: &str = "================================================================================";

/// The `ros2msg` definition of `name` alone (`std_msgs/Header`, without `/msg/`), its
/// dependencies not embedded: what [`super::type_hash`] describes the type from.
pub fn own_definition(name: &str) -> Option<&'static str> {
    DEFINITIONS.iter().find(|(n, _)| *n == name).map(|(_, d)| *d)
}

/// The complex types a definition's fields use, in field order.
fn field_types(definition: &str) -> impl DoubleEndedIterator<Item = &str> {
    definition.lines().filter_map(|line| {
        let ty = line.split_whitespace().next()?;
        let base = ty.split('[').next().unwrap_or(ty);
        base.contains('/').then_some(base)
    })
}

/// The full `ros2msg` schema of `ros2_name` (`nav_msgs/msg/Odometry`): its definition and those
/// of its dependencies, each once, depth first. `None` for a type this tool does not write.
pub fn ros2msg(ros2_name: &str) -> Option<String> {
    let name = ros2_name.replace("/msg/", "/");
    let mut text = own_definition(&name)?.to_owned();
    let mut done = vec![name.clone()];
    let mut stack: Vec<String> = field_types(own_definition(&name)?).rev().map(str::to_owned).collect();
    while let Some(dep) = stack.pop() {
        if done.contains(&dep) {
            continue;
        }
        let definition = own_definition(&dep)?;
        text.push_str(SEPARATOR);
        text.push_str("\nMSG: ");
        text.push_str(&dep);
        text.push('\n');
        text.push_str(definition);
        stack.extend(field_types(definition).rev().map(str::to_owned));
        done.push(dep);
    }
    Some(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_dependency_is_defined_once_after_a_separator() {
        for ty in [
            "nav_msgs/msg/Odometry",
            "sensor_msgs/msg/Imu",
            "sensor_msgs/msg/LaserScan",
            "geometry_msgs/msg/PoseStamped",
            "std_msgs/msg/Float64",
            "diagnostic_msgs/msg/DiagnosticArray",
        ] {
            let text = ros2msg(ty).unwrap_or_else(|| panic!("{ty} has an undefined dependency"));
            for dep in field_types(&text) {
                let heading = format!("{SEPARATOR}\nMSG: {dep}\n");
                assert_eq!(text.matches(&heading).count(), 1, "{ty}: {dep}");
            }
        }
    }

    #[test]
    fn diagnostic_array_embeds_its_status_key_value_header_and_time_in_that_order() {
        let text = ros2msg("diagnostic_msgs/msg/DiagnosticArray").unwrap_or_default();
        let order: Vec<&str> = text.lines().filter_map(|l| l.strip_prefix("MSG: ")).collect();
        assert_eq!(
            order,
            [
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "diagnostic_msgs/DiagnosticStatus",
                "diagnostic_msgs/KeyValue"
            ]
        );
        // The levels as ROS defines them, and `level` a byte (an octet in CDR).
        assert!(text.contains("byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\nbyte level\n"), "{text}");
    }

    #[test]
    fn odometry_schema_starts_with_its_own_fields_then_the_header() {
        let text = ros2msg("nav_msgs/msg/Odometry").unwrap_or_default();
        assert!(text.starts_with("std_msgs/Header header\nstring child_frame_id\n"), "{text}");
        assert!(
            text.contains(&format!("{SEPARATOR}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\n"))
        );
        assert!(ros2msg("std_msgs/msg/String").is_none());
    }
}
