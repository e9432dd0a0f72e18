{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}
{{ m::dynamic_step(name=name, prefix="rsf", input="x", controller=robust, what="robust state feedback", nu=nu) }}
