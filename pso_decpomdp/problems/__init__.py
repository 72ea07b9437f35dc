"""Dec-POMDP problems: each turns a swarm of joint policies into one fitness each."""
