/* glass.sl - clear glass: what trace() sees along the reflected and the refracted ray,
 * weighted by the Fresnel factors of index "ior" (RISpec 3.2 fresnel()), tinted by Cs where it
 * goes through, plus a small highlight. Entering or leaving is told by the side I comes from.
 * The caustics it makes come from the photon pass (Attribute "photon" "shadingmodel"
 * ["glass"]); give "Option "trace" "maxdepth"" a few levels for the light inside.
 */

surface
glass(
    float Kr = 1;
    float Kt = 1;
    float ior = 1.5;
    float Ks = 0.5;
    float roughness = 0.05)
{
    normal Nn = normalize(N);
    vector In = normalize(I);
    /* Outside the surface where I meets N head on: entering, eta = 1 / ior. */
    float entering = In . Nn < 0 ? 1 : 0;
    normal Nf = entering != 0 ? Nn : -Nn;
    float eta = entering != 0 ? 1 / ior : ior;
    float kr, kt;
    vector R, T;
    fresnel(In, Nf, eta, kr, kt, R, T);
    color through = 0;
    if (kt > 0)
        through = trace(P, T);
    Oi = 1;
    Ci = Kr * kr * trace(P, R) + Kt * kt * Cs * through + Ks * specular(Nf, -In, roughness);
}
