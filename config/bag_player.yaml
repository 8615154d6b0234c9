# MCAP player (rus_bag): a bag -> its topics, CDR bytes unchanged. Give the bag per run:
# bag_player --ros-args --params-file config/bag_player.yaml -p bag:=bags/session_001
bag_player:
  ros__parameters:
    bag: ''                          # required
    rate: 1.0                        # 1 = recorded timing, 2 = twice as fast, 0 = flat out
    clock: false                     # publish bag time on /clock (nodes with use_sim_time)
    clock_rate_hz: 100.0
    topics: ''                       # comma-separated; empty = all
    start_offset_s: 0.0
    loop: false                      # false: exit 0 at the end of the bag
    remap: ''                        # from:=to,...
    latched_topics: /safety/state    # transient local even if the bag stores no QoS
    wait_for_subscribers: 0
    delay_s: 0.0
