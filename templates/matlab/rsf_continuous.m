{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}
{{ m::dynamic_continuous(name=name, prefix="rsf", input="x", controller=robust, what="robust state feedback", nu=nu, note="%   xc are the states of the design's frequency weights, which the controller runs itself
%   (W_k filters driven by their outputs' rows of the nominal model; a first-order actuator
%   model, whose force is the output for its control).") }}
