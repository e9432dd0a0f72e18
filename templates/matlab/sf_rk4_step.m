{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}
{{ m::static_rk4_step(name=name, prefix="sf", gain="") }}
