//! `bench_dds_echo`: the transport floor of the node's road -> state latency for the node
//! benchmark. A ros2-client node that republishes every `RoadProfile` it takes from
//! `/bench/rs_echo_in` on `/bench/rs_echo_out` at once, with the node's QoS, woken by the
//! reader the same way the plant loop is. What the node adds to a round trip is the difference.
//!
//! Usage: bench_dds_echo (ends on SIGINT/SIGTERM)

use anyhow::{anyhow, Result};
use half_car::interface::{types, RoadProfile};
use half_car::ros::graph::GraphWatcher;
use half_car::ros::{args, dds_io, node};
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use std::sync::atomic::Ordering;
use std::time::Duration;

fn main() {
    if let Err(e) = run() {
        eprintln!("bench_dds_echo: error: {e:#}");
        std::process::exit(2);
    }
}

fn run() -> Result<()> {
    let a = args::parse(&[], "bench_dds_echo", |_| false)?;
    let stop = node::stop_on_signals()?;
    let (context, mut ros_node) = node::create_node(&a)?;
    let t_in = node::topic(&ros_node, "/bench/rs_echo_in", types::ROAD_PROFILE)?;
    let t_out = node::topic(&ros_node, "/bench/rs_echo_out", types::ROAD_PROFILE)?;
    let mut sub = ros_node.create_subscription::<RoadProfile>(&t_in, Some(dds_io::default_qos())).map_err(|e| anyhow!("{e:?}"))?;
    let publisher = ros_node.create_publisher::<RoadProfile>(&t_out, Some(dds_io::loop_qos())).map_err(|e| anyhow!("{e:?}"))?;
    let graph = GraphWatcher::start(&context, &mut ros_node, |w| eprintln!("[WARN] {w}"))?;
    let mut poll = Poll::new()?;
    poll.registry().register(&mut sub, Token(0), Interest::READABLE)?;
    let mut events = Events::with_capacity(8);
    while !stop.load(Ordering::Relaxed) {
        let _ = poll.poll(&mut events, Some(Duration::from_millis(100)));
        while let Ok(Some((m, _))) = sub.take() {
            let _ = publisher.publish(m);
        }
    }
    drop(publisher);
    drop(sub);
    node::leave_graph(context, ros_node, graph);
    Ok(())
}
