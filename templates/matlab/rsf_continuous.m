{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function [xc_dot, u] = {{ name }}_rsf_continuous(xc, x)
%{{ name | upper }}_RSF_CONTINUOUS  The robust state feedback in continuous time.
%   [xc_dot, u] = {{ name }}_rsf_continuous(xc, x): xc_dot = Ac xc + Bc x, u = Cc xc + Dc x.
%   xc are the states of the design's frequency weights, which the controller runs itself
%   (W_k filters driven by their outputs' rows of the nominal model; a first-order actuator
%   model, whose force is the output for its control).
x = x(:);
xc_dot = zeros({% if robust %}{{ robust.order }}{% else %}0{% endif %}, 1);
u = zeros({{ nu }}, 1);
{%- if robust %}
{{- m::body(r=robust.continuous) }}
{%- endif %}
end
