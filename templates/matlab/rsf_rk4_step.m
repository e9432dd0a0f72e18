{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}
{%- if robust and robust.order > 0 %}
{{ m::dynamic_rk4_step(name=name, prefix="rsf", controller="robust controller") }}

function [dx, dxc] = closed_loop(m, x, xc, d)
[dxc, u] = {{ name }}_rsf_continuous(xc, x);
dx = m.A * x + m.B * u + m.E * d;
end
{%- else %}
{{ m::static_rk4_step(name=name, prefix="rsf", gain=" (robust K)") }}
{%- endif %}
