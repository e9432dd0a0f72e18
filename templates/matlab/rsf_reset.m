{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}
{{ m::dynamic_reset(name=name, prefix="rsf", controller=robust, what="robust state feedback") }}
